// Self-test images report a fault on the semihosting console and fail at once, instead of resetting
// (the flight images' default, crash_record.cpp), so a host test sees what went wrong.
#include "crash_record.hpp"
#include "json_line.hpp"
#include "semihosting.hpp"

extern "C" [[noreturn]] void after_fault(const swarm::mcu::CrashRecord& r) {
  swarm::mcu::JsonLine line;
  line.string("fault", swarm::mcu::to_string(r.kind));
  line.field("pc", r.pc);
  line.field("lr", r.lr);
  line.field("cfsr", r.cfsr);
  line.field("hfsr", r.hfsr);
  swarm::mcu::semihosting::write(line.finish());
  swarm::mcu::semihosting::exit(false);
}
