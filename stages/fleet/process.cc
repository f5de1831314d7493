#include "stages/fleet/process.h"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/error.h"

namespace strata::fleet {
namespace {

// posix_spawn would do for the logged case, but the captured case needs a pipe read while the
// child runs; one fork/exec path serves both.
ProcessResult Run(const std::vector<std::string>& argv, int out_fd, bool capture,
                  size_t max_bytes) {
  if (argv.empty()) throw Error("fleet: an empty command");
  int pipe_fds[2] = {-1, -1};
  if (capture && pipe(pipe_fds) != 0) {
    throw Error("fleet: cannot create a pipe: " + std::string(std::strerror(errno)));
  }
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw Error("fleet: cannot fork: " + std::string(std::strerror(errno)));
  if (pid == 0) {
    const int fd = capture ? pipe_fds[1] : out_fd;
    dup2(fd, STDOUT_FILENO);
    dup2(fd, STDERR_FILENO);
    const int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    if (capture) {
      close(pipe_fds[0]);
      close(pipe_fds[1]);
    }
    execvp(args[0], args.data());
    const std::string message = "fleet: cannot run " + argv[0] + ": " + std::strerror(errno) + "\n";
    (void)!write(STDERR_FILENO, message.data(), message.size());
    _exit(127);
  }
  ProcessResult result;
  if (capture) {
    close(pipe_fds[1]);
    char buffer[65536];
    while (true) {
      const ssize_t n = read(pipe_fds[0], buffer, sizeof buffer);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) break;
      const size_t keep =
          std::min<size_t>(n, max_bytes - std::min(max_bytes, result.output.size()));
      result.output.append(buffer, keep);
    }
    close(pipe_fds[0]);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw Error("fleet: waitpid: " + std::string(std::strerror(errno)));
  }
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  if (result.exit_code == 127 && result.output.find("fleet: cannot run") != std::string::npos) {
    throw Error("fleet: cannot run " + argv[0] + " (is it installed and on PATH?)");
  }
  return result;
}

}  // namespace

ProcessResult RunLogged(const std::vector<std::string>& argv, const std::filesystem::path& log) {
  const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0)
    throw ErrorInFile(log, "cannot open for writing: " + std::string(std::strerror(errno)));
  try {
    ProcessResult r = Run(argv, fd, false, 0);
    close(fd);
    return r;
  } catch (...) {
    close(fd);
    throw;
  }
}

ProcessResult RunCaptured(const std::vector<std::string>& argv, size_t max_bytes) {
  return Run(argv, -1, true, max_bytes);
}

}  // namespace strata::fleet
