// The `sapps` command line: thin, it parses, loads the config and calls down.
#include <malloc.h>

#include <filesystem>
#include <iostream>

#include "apps/cli.hpp"
#include "core/error.hpp"
#include "envs/plant/plant_link.hpp"

int main(int argc, char** argv) {
  using namespace sapps;
  // Keep large blocks (Eigen's packing buffers, screens) in the heap instead of returning them to
  // the OS after each use: glibc's defaults make every such allocation page-fault.
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  CLI::App app{"sapps: wavefront-sensorless adaptive optics simulation and smooth RL"};
  app.require_subcommand(1);
  cli::add_env_commands(app);
  cli::add_baseline_command(app);
  cli::add_bench_commands(app);
  cli::add_render_command(app);
  cli::add_demo_command(app);
  cli::add_train_commands(app);
  cli::add_config_commands(app);
  cli::add_pipeline_command(app);
  cli::add_sweep_command(app);
  cli::add_tune_command(app);
  cli::add_deploy_commands(app);
  cli::add_report_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);  // --help and --version are "errors" that exit 0
    if (code == 0) return cli::kExitOk;
    cli::print_json(cli::usage_error_json(e));
    return cli::kExitBadInput;
  } catch (const ConfigError& e) {
    std::cerr << "error: " << e.what() << "\n";
    cli::print_json({{"error", e.what()}, {"key", e.key()}});
    return cli::kExitBadInput;
  } catch (const InputError& e) {
    std::cerr << "error: " << e.what() << "\n";
    cli::print_json({{"error", e.what()}});
    return cli::kExitBadInput;
  } catch (const MalformedFileError& e) {
    std::cerr << "error: " << e.what() << "\n";
    cli::print_json({{"error", e.what()}, {"offset", e.offset()}});
    return cli::kExitBadInput;
  } catch (const FileError& e) {
    std::cerr << "error: " << e.what() << "\n";
    cli::print_json({{"error", e.what()}});
    return cli::kExitBadInput;
  } catch (const std::filesystem::filesystem_error& e) {
    // A path the user gave that cannot be used (a file where a folder is needed, a read-only place).
    std::cerr << "error: " << e.what() << "\n";
    cli::print_json({{"error", e.what()}, {"path", e.path1().string()}});
    return cli::kExitBadInput;
  } catch (const PlantError& e) {
    // The plant was commanded to a safe stop (the message says whether it acknowledged).
    std::cerr << "error: plant: " << e.what() << "\n";
    cli::print_json({{"error", e.what()}, {"plant", true}});
    return cli::kExitFailure;
  } catch (const std::exception& e) {
    std::cerr << "internal error: " << e.what() << "\n";
    cli::print_json({{"error", e.what()}});
    return cli::kExitFailure;
  }
  return cli::kExitOk;
}
