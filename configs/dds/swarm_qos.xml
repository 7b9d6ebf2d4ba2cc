<?xml version="1.0" encoding="UTF-8" ?>
<!-- QoS of every swarm participant, writer and reader. Code names a profile; it never sets QoS.
     Load with SWARM_QOS_FILE or the default configs/dds/swarm_qos.xml. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- Every keyed topic holds up to 1000 vehicles (instances): Fast DDS defaults to 10. -->
    <!-- UDP only, no shared memory (the transport below, and data sharing OFF in every reader's
         and writer's QoS): a process killed with SIGKILL leaves its shared-memory ports and
         segments behind, and the survivors stall on them for seconds or log errors about them; on
         loopback UDP costs little.
         Socket buffers of 4 MB to receive and 1 MB to send: with the kernel's default (212 kB) a
         recorder of 500 vehicles and more loses 4-17 % of their telemetry, which a fleet process
         writes back to back; 4 MB loses none at 1,000. The kernel caps them at
         net.core.rmem_max / wmem_max without a word (raise those on the host if they are lower);
         a value below 65500 (the largest datagram) would keep every participant from starting.
         The participant's <listenSocketBufferSize> would not apply: it sizes the builtin
         transports only, which this profile turns off. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>swarm_udp</transport_id>
        <type>UDPv4</type>
        <sendBufferSize>1048576</sendBufferSize>
        <receiveBufferSize>4194304</receiveBufferSize>
      </transport_descriptor>
    </transport_descriptors>

    <!-- Participants announce themselves every second and are dropped after 10 s of silence (the
         default lease is 20 s): a ground station forgets a dead process within 10 s, while the
         vehicle-level liveliness below (1 s) is what marks a vehicle LOST. A lease of three
         announcements (3 s) expired now and then over a link that loses a fifth of its packets:
         the processes unmatched, and commands went unanswered for 15 s (lossy_link_test); ten
         lost in a row are a dead link. -->
    <participant profile_name="swarm_participant" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>swarm_udp</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseDuration><sec>10</sec><nanosec>0</nanosec></leaseDuration>
            <leaseAnnouncement><sec>1</sec><nanosec>0</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>

    <!-- Telemetry: best effort, keep last 1. A late sample is worth less than the next one, and
         a retransmission would only delay it. -->
    <data_writer profile_name="telemetry_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="telemetry_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- Status (heartbeat): reliable, keep last 1 per vehicle, and liveliness MANUAL_BY_TOPIC with
         a 1 s lease. The vehicle's control loop writes it, so a hung loop (SIGSTOP, a deadlock)
         stops the assertions exactly like a dead process: the reader sees liveliness lost within
         1 s plus one announcement, well inside the 1.5 s the swarm requires. -->
    <data_writer profile_name="status_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_writer>
    <data_reader profile_name="status_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
        <liveliness>
          <kind>MANUAL_BY_TOPIC</kind>
          <lease_duration><sec>1</sec><nanosec>0</nanosec></lease_duration>
        </liveliness>
      </qos>
    </data_reader>

    <!-- Commands and their acknowledgements: reliable, keep last 32 per key, volatile. A command
         must not be lost, but one sent before a vehicle existed must not be executed when it
         appears. A reader delivers in order, so a lost sample holds back every later one (the
         commander's resends too) until the writer's next heartbeat has it repaired: heartbeats
         every 100 ms instead of Fast DDS's 3 s, or over a link that loses a fifth of its packets
         some commands go unanswered for 15 s (lossy_link_test). -->
    <data_writer profile_name="command_writer">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>100000000</nanosec></heartbeatPeriod>
      </times>
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>32000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="command_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>32</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>32000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>32</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
    </data_reader>

    <!-- Trajectories: reliable and transient-local, keep last 1 per vehicle, so a vehicle that
         restarts (or joins late) receives its current plan. -->
    <data_writer profile_name="trajectory_writer">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_writer>
    <data_reader profile_name="trajectory_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>5000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
    </data_reader>
    <!-- The recorder's readers: they must match whatever the writers offer, so that nothing is
         missed: best effort where writers are best effort (a reliable reader would not match
         them), reliable for the reliable topics, transient-local for trajectories (a recorder
         started after a plan was sent still gets it). Deep per-vehicle histories so that a burst
         waits for the recorder's next take instead of replacing unread samples; memory is
         reserved as samples come (trajectories are large, and most topics small). -->
    <data_reader profile_name="recorder_best_effort_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>200000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>200</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>BEST_EFFORT</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>
    <data_reader profile_name="recorder_reliable_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>200</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>200000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>200</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>VOLATILE</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>
    <data_reader profile_name="recorder_durable_reader">
      <topic>
        <historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos>
        <resourceLimitsQos>
          <max_samples>1000</max_samples>
          <max_instances>1000</max_instances>
          <max_samples_per_instance>1</max_samples_per_instance>
        </resourceLimitsQos>
      </topic>
      <qos>
        <data_sharing><kind>OFF</kind></data_sharing>
        <reliability><kind>RELIABLE</kind></reliability>
        <durability><kind>TRANSIENT_LOCAL</kind></durability>
      </qos>
      <historyMemoryPolicy>DYNAMIC</historyMemoryPolicy>
    </data_reader>
  </profiles>
</dds>
