// One listening socket that speaks HTTP and WebSocket (websocketpp on standalone asio), run on a
// thread of its own. Callers see clients as numbers and never block: sending queues the bytes for
// the socket, and a client whose queue grows past the limit (it stopped reading) is dropped, so a
// stalled browser can never hold up the DDS side that feeds it.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace swarm::gs::web {

using ClientId = std::uint64_t;

struct HttpReply {
  int status = 404;
  std::string content_type = "text/plain; charset=utf-8";
  std::string body;
};

// A socket that could not be opened: the address and why.
class WebError : public std::runtime_error {
 public:
  enum class Kind { kBadAddress, kCannotListen };
  WebError(Kind kind, const std::string& what) : std::runtime_error(what), kind_(kind) {}
  Kind kind() const { return kind_; }

 private:
  Kind kind_;
};

struct WsHandlers {
  // A WebSocket upgrade to `path` offering `subprotocols`: true to accept, with the one chosen in
  // `chosen` ("" for none). Unset: refuse every upgrade.
  std::function<bool(const std::string& path, const std::vector<std::string>& subprotocols,
                     std::string& chosen)>
      accept;
  std::function<void(ClientId, const std::string& path)> open;
  std::function<void(ClientId, const std::string& text)> text;
  std::function<void(ClientId, const std::string& bytes)> binary;
  std::function<void(ClientId)> close;
  // A plain HTTP request (method, path with its query). Unset: 404.
  std::function<HttpReply(const std::string& method, const std::string& target)> http;
};

class WsEndpoint {
 public:
  // Listens on bind:port (port 0: a free one, see port()). Throws WebError naming the address.
  WsEndpoint(const std::string& bind, std::uint16_t port, WsHandlers handlers,
             std::size_t max_queued_bytes);
  // Starts the endpoint's thread: connections are taken from then on, and the handlers run on it,
  // one at a time. Separate from the constructor so that an owner whose handlers use the endpoint
  // has it in place before the first one runs.
  void start();
  ~WsEndpoint();  // closes every connection, joins the thread
  WsEndpoint(const WsEndpoint&) = delete;
  WsEndpoint& operator=(const WsEndpoint&) = delete;

  std::uint16_t port() const;
  // From any thread. False if the client is gone or was dropped for a full queue (this call may
  // be the one that drops it).
  bool send_text(ClientId client, std::string text);
  bool send_binary(ClientId client, std::string bytes);  // bytes as they go on the wire
  // To every client connected now.
  void broadcast_text(std::string text);
  // Closes one connection with a reason the client sees.
  void close(ClientId client, const std::string& reason);
  std::size_t clients() const;
  // Clients dropped because they did not read what was sent to them.
  std::uint64_t dropped() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace swarm::gs::web
