// binpick serve: picking steps for a robot controller, one JSON request per line on stdin
// (or on each connection to a Unix socket), one JSON answer per line back
// (pipeline/serve.hpp), the state in memory.
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <iostream>

#include "binpick/error.hpp"
#include "binpick/io/folder_lock.hpp"
#include "binpick/io/pcd_io.hpp"
#include "binpick/pipeline/cell_setup.hpp"
#include "binpick/pipeline/picker.hpp"
#include "binpick/pipeline/serve.hpp"
#include "commands.hpp"

namespace binpick::cli {
namespace {

struct ServeOptions : StateFolderOptions {
  std::optional<fs::path> socket;
};

bool send_all(int fd, const std::string& bytes) {
  for (std::size_t sent = 0; sent < bytes.size();) {
    const ssize_t m = ::send(fd, bytes.data() + sent, bytes.size() - sent, MSG_NOSIGNAL);
    if (m < 0 && errno == EINTR) continue;
    if (m <= 0) return false;
    sent += static_cast<std::size_t>(m);
  }
  return true;
}

// Serves the clients of a Unix stream socket at `path`, one connection after another, until
// the process is stopped: each connection's lines answered in order.
void serve_socket(const fs::path& path, const std::function<std::string(const std::string&)>& answer) {
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  if (path.string().size() >= sizeof(address.sun_path)) throw InputError(path.string(), "--socket", "path too long for a Unix socket");
  std::strcpy(address.sun_path, path.c_str());
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) throw InputError(path.string(), "--socket", "exists and is not a socket");
    ::unlink(path.c_str());  // a socket left by a process that stopped
  }
  const int listener = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (listener < 0 || ::bind(listener, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) != 0 || ::listen(listener, 4) != 0)
    throw IoError(path.string(), std::string("cannot listen: ") + std::strerror(errno));
  progress("serving on " + path.string());
  for (;;) {
    const int client = ::accept4(listener, nullptr, nullptr, SOCK_CLOEXEC);
    if (client < 0) {
      if (errno == EINTR) continue;
      throw IoError(path.string(), std::string("accept failed: ") + std::strerror(errno));
    }
    std::string pending;
    char buffer[65536];
    for (bool open = true; open;) {
      const ssize_t n = ::read(client, buffer, sizeof(buffer));
      if (n < 0 && errno == EINTR) continue;
      open = n > 0;
      if (open)
        pending.append(buffer, static_cast<std::size_t>(n));
      else if (!pending.empty())
        pending += '\n';  // the last line, without its newline
      for (std::size_t end; (end = pending.find('\n')) != std::string::npos;) {
        const std::string line = pending.substr(0, end);
        pending.erase(0, end + 1);
        if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
        if (!send_all(client, answer(line) + "\n")) {  // the client went away
          open = false;
          break;
        }
      }
    }
    ::close(client);
  }
}

int run_serve(const ServeOptions& o) {
  const auto cell = load_cell(o.cell);
  const io::FolderLock lock(o.state, o.wait);  // one step at a time per state folder
  auto picker = state_folder_picker(cell, o);
  int number = 0;
  const auto answer = [&](const std::string& line) {
    try {
      const auto request = pipeline::parse_step_request(line, "request " + std::to_string(++number), cell.limits);
      std::vector<Eigen::Vector3f> points = request.points_camera;
      Pose T_world_camera = request.T_world_camera.value_or(Pose::Identity());
      if (request.cloud) {
        const auto capture = io::load_capture(*request.cloud, cell.limits);
        points = capture_points(capture, *request.cloud);
        if (!request.T_world_camera) T_world_camera = capture.T_world_camera;
      }
      if (request.last_pick_held) picker.report_last_pick(*request.last_pick_held);
      const auto result = picker.step(points, T_world_camera, request.picked);
      picker.save(o.state);  // before the answer: an answered step is never lost
      return pipeline::step_answer(result, request);
    } catch (const InputError& e) {
      return pipeline::error_answer(e.what(), "input", line);
    } catch (const IoError& e) {
      return pipeline::error_answer(e.what(), "io", line);
    } catch (const std::exception& e) {
      return pipeline::error_answer(e.what(), "failure", line);
    }
  };
  if (o.socket) {
    serve_socket(*o.socket, answer);
    return 0;
  }
  progress("serving: one JSON request per line on stdin (state in " + o.state.string() + ")");
  for (std::string line; std::getline(std::cin, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) std::cout << answer(line) << std::endl;
  return 0;
}

}  // namespace

Command add_serve(CLI::App& app) {
  auto o = std::make_shared<ServeOptions>();
  CLI::App* cmd = app.add_subcommand("serve", summary_of("serve"));
  add_state_folder_options(cmd, *o, "state folder: loaded at the start, saved after every step");
  cmd->add_option("--socket", o->socket, "listen on this Unix socket instead of stdin (clients one after another)");
  return {cmd, [o] { return run_serve(*o); }};
}

}  // namespace binpick::cli
