// The penumbra command line as an object: subcommands are registered on a CLI11
// app and run by main(). Every bad input or usage error prints one line on stderr and returns 2.
#pragma once
#include <CLI/CLI.hpp>

#include <functional>
#include <vector>

namespace penumbra::cli {

class CommandLine {
 public:
  CommandLine();
  // Parses and runs; returns the process exit code (0 ok, 2 bad input or usage, 1 internal).
  int run(int argc, char** argv);

  // Used by the per-command files to declare themselves.
  void add(CLI::App* sub, std::function<int()> run) { commands_.push_back({sub, std::move(run)}); }
  CLI::App& app() { return app_; }

 private:
  struct Command {
    CLI::App* app;
    std::function<int()> run;
  };
  CLI::App app_;
  std::vector<Command> commands_;
};

// Commands defined in their own files (cli/cmd_*.cpp).
void add_mesh_command(CommandLine& cli);
void add_verify_command(CommandLine& cli);
void add_bake_command(CommandLine& cli);
void add_animate_command(CommandLine& cli);

}  // namespace penumbra::cli
