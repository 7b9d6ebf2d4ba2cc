// Compiled as C++17: websocketpp 0.8.2 (Debian 12) does not build as C++20. Nothing of it leaks
// into the header.
#define ASIO_STANDALONE
#include "swarm/groundstation/ws_endpoint.hpp"

#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <atomic>
#include <map>
#include <mutex>
#include <thread>

namespace swarm::gs::web {

namespace {
using Server = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
}  // namespace

struct WsEndpoint::Impl {
  Server server;
  WsHandlers handlers;
  std::size_t max_queued = 0;
  std::thread thread;
  std::uint16_t port = 0;

  // Touched by the endpoint's thread and by senders on others.
  mutable std::mutex mutex;
  ClientId next_id = 1;
  std::map<ClientId, Hdl> open;
  std::map<Hdl, ClientId, std::owner_less<Hdl>> ids;
  std::atomic<std::uint64_t> dropped{0};
  std::atomic<std::uint64_t> handler_failures{0};

  ClientId id_of(const Hdl& h) {
    std::lock_guard<std::mutex> lock(mutex);
    auto it = ids.find(h);
    return it == ids.end() ? 0 : it->second;
  }

  // Runs on the endpoint's thread (posted there), so websocketpp is only ever used from it.
  void deliver(ClientId client, std::string payload, websocketpp::frame::opcode::value op) {
    Hdl h;
    {
      std::lock_guard<std::mutex> lock(mutex);
      auto it = open.find(client);
      if (it == open.end()) return;
      h = it->second;
    }
    std::error_code ec;
    Server::connection_ptr con = server.get_con_from_hdl(h, ec);
    if (ec || !con) return;
    if (con->get_buffered_amount() + payload.size() > max_queued) {
      drop(client, h, "the client does not read what it is sent");
      return;
    }
    con->send(payload, op);  // an error here means the connection is closing: nothing to do
  }

  // From any thread: hands the payload to the endpoint's thread, false if the client is gone.
  bool post(ClientId client, std::string payload, websocketpp::frame::opcode::value op) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!open.count(client)) return false;
    }
    asio::post(server.get_io_service(), [this, client, p = std::move(payload), op]() mutable {
      deliver(client, std::move(p), op);
    });
    return true;
  }

  void drop(ClientId client, const Hdl& h, const std::string& reason) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!open.erase(client)) return;
      ids.erase(h);
    }
    ++dropped;
    std::error_code ec;
    server.close(h, websocketpp::close::status::policy_violation, reason, ec);
    if (handlers.close) handlers.close(client);
  }
};

WsEndpoint::WsEndpoint(const std::string& bind, std::uint16_t port, WsHandlers handlers,
                       std::size_t max_queued_bytes)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.handlers = std::move(handlers);
  m.max_queued = max_queued_bytes;
  m.server.clear_access_channels(websocketpp::log::alevel::all);
  m.server.clear_error_channels(websocketpp::log::elevel::all);
  std::error_code ec;
  m.server.init_asio(ec);
  if (ec)
    throw WebError(WebError::Kind::kCannotListen, "cannot start the network loop: " + ec.message());
  m.server.set_reuse_addr(true);
  // A dropped client's close frame waits behind what it did not read: cut it after a second.
  m.server.set_close_handshake_timeout(1000);
  // A fixed send buffer (no autotuning to megabytes) keeps what a client that stopped reading
  // holds in the kernel small, so the queue limit, not the kernel, decides when it is dropped;
  // 256 KiB still carries tens of MB/s on a LAN. No Nagle: a state update goes out at once.
  m.server.set_socket_init_handler([](Hdl, asio::ip::tcp::socket& socket) {
    std::error_code option_ec;  // an option refused leaves the kernel's default: still works
    socket.set_option(asio::socket_base::send_buffer_size(256 * 1024), option_ec);
    socket.set_option(asio::ip::tcp::no_delay(true), option_ec);
  });

  m.server.set_validate_handler([&m](Hdl h) {
    Server::connection_ptr con = m.server.get_con_from_hdl(h);
    if (!m.handlers.accept) return false;
    std::string chosen;
    if (!m.handlers.accept(con->get_resource(), con->get_requested_subprotocols(), chosen))
      return false;
    if (!chosen.empty()) con->select_subprotocol(chosen);
    return true;
  });
  m.server.set_open_handler([&m](Hdl h) {
    ClientId id;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      id = m.next_id++;
      m.open.emplace(id, h);
      m.ids.emplace(h, id);
    }
    if (m.handlers.open) m.handlers.open(id, m.server.get_con_from_hdl(h)->get_resource());
  });
  auto closed = [&m](Hdl h) {
    ClientId id = 0;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      auto it = m.ids.find(h);
      if (it == m.ids.end()) return;  // already dropped
      id = it->second;
      m.ids.erase(it);
      m.open.erase(id);
    }
    if (m.handlers.close) m.handlers.close(id);
  };
  m.server.set_close_handler(closed);
  m.server.set_fail_handler(closed);
  m.server.set_message_handler([&m](Hdl h, Server::message_ptr msg) {
    const ClientId id = m.id_of(h);
    if (!id) return;
    if (msg->get_opcode() == websocketpp::frame::opcode::text) {
      if (m.handlers.text) m.handlers.text(id, msg->get_payload());
    } else if (m.handlers.binary) {
      m.handlers.binary(id, msg->get_payload());
    }
  });
  m.server.set_http_handler([&m](Hdl h) {
    Server::connection_ptr con = m.server.get_con_from_hdl(h);
    HttpReply reply;
    if (m.handlers.http) {
      reply = m.handlers.http(con->get_request().get_method(), con->get_resource());
    } else {
      reply.body = "not found\n";
    }
    con->set_status(static_cast<websocketpp::http::status_code::value>(reply.status));
    con->replace_header("Content-Type", reply.content_type);
    con->replace_header("Cache-Control", "no-store");
    con->set_body(reply.body);
  });

  asio::ip::address address = asio::ip::make_address(bind, ec);
  if (ec)
    throw WebError(WebError::Kind::kBadAddress, "--bind: '" + bind + "' is not an IP address");
  const std::string where = bind + ":" + std::to_string(port);
  m.server.listen(asio::ip::tcp::endpoint(address, port), ec);
  if (ec)
    throw WebError(WebError::Kind::kCannotListen,
                   "cannot listen on " + where + ": " + ec.message());
  m.port = m.server.get_local_endpoint(ec).port();
  if (ec)
    throw WebError(WebError::Kind::kCannotListen,
                   "cannot read the port bound on " + where + ": " + ec.message());
  m.server.start_accept(ec);
  if (ec)
    throw WebError(WebError::Kind::kCannotListen,
                   "cannot accept on " + where + ": " + ec.message());
}

void WsEndpoint::start() {
  Impl& m = *impl_;
  if (m.thread.joinable()) return;
  m.thread = std::thread([&m] {
    // A handler that throws must not end the process: the loop goes on with the next event.
    for (;;) {
      try {
        m.server.run();
        return;
      } catch (const std::exception&) {
        ++m.handler_failures;
      }
    }
  });
}

WsEndpoint::~WsEndpoint() {
  Impl& m = *impl_;
  asio::post(m.server.get_io_service(), [&m] {
    std::error_code ec;
    m.server.stop_listening(ec);
    std::vector<Hdl> all;
    {
      std::lock_guard<std::mutex> lock(m.mutex);
      for (const auto& [id, h] : m.open) all.push_back(h);
    }
    for (const Hdl& h : all) m.server.close(h, websocketpp::close::status::going_away, "", ec);
  });
  // The close handshakes get a moment; a client that does not answer is cut.
  for (int i = 0; i < 50 && clients() > 0; ++i)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  m.server.stop();
  if (m.thread.joinable()) m.thread.join();
}

std::uint16_t WsEndpoint::port() const { return impl_->port; }

bool WsEndpoint::send_text(ClientId client, std::string text) {
  return impl_->post(client, std::move(text), websocketpp::frame::opcode::text);
}

bool WsEndpoint::send_binary(ClientId client, std::string bytes) {
  return impl_->post(client, std::move(bytes), websocketpp::frame::opcode::binary);
}

void WsEndpoint::broadcast_text(std::string text) {
  asio::post(impl_->server.get_io_service(), [m = impl_.get(), t = std::move(text)] {
    std::vector<ClientId> all;
    {
      std::lock_guard<std::mutex> lock(m->mutex);
      for (const auto& [id, h] : m->open) all.push_back(id);
    }
    for (ClientId c : all) m->deliver(c, t, websocketpp::frame::opcode::text);
  });
}

void WsEndpoint::close(ClientId client, const std::string& reason) {
  asio::post(impl_->server.get_io_service(), [m = impl_.get(), client, reason] {
    Hdl h;
    {
      std::lock_guard<std::mutex> lock(m->mutex);
      auto it = m->open.find(client);
      if (it == m->open.end()) return;
      h = it->second;
    }
    std::error_code ec;
    m->server.close(h, websocketpp::close::status::normal, reason, ec);
  });
}

std::size_t WsEndpoint::clients() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  return impl_->open.size();
}

std::uint64_t WsEndpoint::dropped() const { return impl_->dropped.load(); }

}  // namespace swarm::gs::web
