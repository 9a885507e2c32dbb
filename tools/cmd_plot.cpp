// rins plot: figures and a self-contained HTML report of an output folder (tools/plot.hpp).

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <map>
#include <memory>
#include <system_error>

#include "tools/commands.hpp"
#include "tools/plot.hpp"

extern char** environ;

namespace rins::tools::cli {
namespace {

/// The --plots requests of the commands, by their CLI11 app (std::map: the nodes stay put).
struct PlotsRequest {
  const std::string* out_dir = nullptr;
  bool requested = false;
};
std::map<const CLI::App*, PlotsRequest>& plots_requests() {
  static std::map<const CLI::App*, PlotsRequest> requests;
  return requests;
}

std::filesystem::path executable_dir() {
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  return ec ? std::filesystem::path() : exe.parent_path();
}

/// $RINS_PYTHON; else the system's /usr/bin/python3 (where Debian's python3-matplotlib is), not a
/// python3 earlier on PATH (pyenv, a venv); else python3 on PATH.
std::string plot_python() {
  if (const char* env = std::getenv("RINS_PYTHON"); env != nullptr && *env != '\0') return env;
  std::error_code ec;
  if (std::filesystem::is_regular_file("/usr/bin/python3", ec)) return "/usr/bin/python3";
  return "python3";
}

}  // namespace

std::filesystem::path find_plot_script() {
  std::vector<std::filesystem::path> candidates;
  if (const char* env = std::getenv("RINS_PLOT_SCRIPT"); env != nullptr && *env != '\0') return env;
  if (const auto dir = executable_dir(); !dir.empty()) candidates.push_back(dir / ".." / "share" / "rins" / "rins_plot.py");
  candidates.emplace_back(RINS_PLOT_SCRIPT_SOURCE);
  for (const auto& c : candidates) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(c, ec)) return c.lexically_normal();
  }
  return {};
}

int run_plot_script(const std::filesystem::path& dir, const std::vector<std::string>& compare,
                    const std::string& from_command) {
  const std::string who = from_command.empty() ? "plot" : from_command + " --plots";
  const std::string keep = from_command.empty() ? "" : "; the numerical outputs are written and unchanged";
  const std::filesystem::path script = find_plot_script();
  if (script.empty()) {
    note(who + ": no figures made: the plot script rins_plot.py is not installed (looked beside the executable in "
         "../share/rins and in " RINS_PLOT_SCRIPT_SOURCE "; set RINS_PLOT_SCRIPT)" + keep);
    return -1;
  }
  const std::string python = plot_python();
  std::vector<std::string> args{python, script.string(), dir.string()};
  for (const auto& c : compare) args.insert(args.end(), {"--compare", c});
  if (!from_command.empty()) args.insert(args.end(), {"--from-command", from_command});
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);

  std::cout.flush();
  std::cerr.flush();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, "/dev/null", O_RDONLY, 0);  // never waits for input
  pid_t pid = 0;
  const int err = posix_spawnp(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (err != 0) {
    note(who + ": no figures made: cannot run " + python + " (" + std::strerror(err) +
         "; install python3 and python3-matplotlib, or set RINS_PYTHON)" + keep);
    return -1;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      note(who + ": no figures made: waiting for the plot script failed (" + std::strerror(errno) + ")" + keep);
      return -1;
    }
  if (WIFEXITED(status)) {
    const int code = WEXITSTATUS(status);
    if (code > 3)  // not one of the script's own statuses (it printed nothing we know of)
      note(who + ": no figures made: " + python + " " + script.string() + " exited with status " +
           std::to_string(code) + keep);
    return code;
  }
  note(who + ": no figures made: the plot script was killed by signal " + std::to_string(WTERMSIG(status)) + keep);
  return -1;
}

void add_plots_flag(CLI::App& sub, const std::string* out_dir) {
  PlotsRequest& r = plots_requests()[&sub];
  r.out_dir = out_dir;
  sub.add_flag("--plots", r.requested,
               "after the run (its outputs written, whatever its exit status), draw its figures into DIR/plots/ and "
               "DIR/report.html (rins plot DIR); never changes the outputs or the exit status");
}

void plots_after_run(const CLI::App* app) {
  try {
    const auto it = plots_requests().find(app);
    if (it == plots_requests().end() || !it->second.requested) return;
    run_plot_script(*it->second.out_dir, {}, app->get_name());
  } catch (const std::exception& e) {  // a plot step never turns a good run into a failed one
    note(app->get_name() + " --plots: no figures made: " + e.what() + "; the numerical outputs are written and unchanged");
  }
}

Command add_plot(CLI::App& app) {
  struct Options {
    std::string dir;
    std::vector<std::string> compare;
  };
  auto opt = std::make_shared<Options>();
  auto status = std::make_shared<ExitCode>(kOk);
  CLI::App* sub = add_command(
      app, "plot",
      "Figures of an output folder of rins (calibrate, navigate or run, consistency, allan, tune, observability; the "
      "kind is found from its files) as PNG in DIR/plots/ and one self-contained DIR/report.html with the result "
      "table; with --compare, other navigate folders drawn on the same axes (the azimuth error of X locked against "
      "X flipping, paper Fig 6). Uses python3 with matplotlib (Debian: python3-matplotlib); RINS_PYTHON names another "
      "interpreter, RINS_PLOT_SCRIPT another script");
  sub->add_option("DIR", opt->dir, "output folder of a rins command")->required();
  sub->add_option("--compare", opt->compare, "another output folder of the same kind, repeatable");
  return {sub,
          [opt, status] {
            const int code = run_plot_script(opt->dir, opt->compare);
            *status = code == 0 ? kOk : code == 2 ? kBadInput : kInternal;
          },
          [status] { return *status; }};
}

}  // namespace rins::tools::cli
