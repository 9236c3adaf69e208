// The simulator's own control interface: a UNIX-domain stream socket taking one command per line
// and answering one line of JSON per command (see sim/scenarios/README.md for the commands).
// Serviced from the simulation loop with poll(); no threads.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace kestrel::sim {

class ControlServer {
 public:
  /// Returns the reply (one line of JSON, without the newline) to a command line.
  using Handler = std::function<std::string(const std::string& line)>;

  /// Binds and listens at `path` (an old socket file there is replaced; anything else is an
  /// error). Throws std::runtime_error.
  explicit ControlServer(const std::string& path);
  ~ControlServer();  // closes the clients and removes the socket file
  ControlServer(const ControlServer&) = delete;
  ControlServer& operator=(const ControlServer&) = delete;

  /// Accepts clients, reads complete lines and answers them; never blocks.
  void service(const Handler& handler);
  const std::string& path() const { return path_; }

 private:
  struct Client {
    int fd;
    std::string in;
  };
  std::string path_;
  int listen_fd_ = -1;
  std::vector<Client> clients_;
};

}  // namespace kestrel::sim
