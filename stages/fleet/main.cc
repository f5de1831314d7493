#include <unistd.h>

#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "common/cli.h"
#include "common/error.h"
#include "stages/fleet/fleet.h"

namespace {
namespace fs = std::filesystem;

fs::path SelfPath() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("strata-fleet") : self;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace strata::fleet;
  strata::cli::Tool tool("strata-fleet",
                         "Compiles a fleet of logs (formats/fleet): one `make map` per row, "
                         "locally or as Slurm job arrays, with its status.");
  CLI::App& app = tool.app();
  app.require_subcommand(1);
  fs::path fleet_file, out, repo = fs::current_path(), bin = SelfPath().parent_path(), makefile;
  std::string retry, engine = "local", partition;
  size_t row = 0;
  double wait_s = 0, timeout_s = 3600;
  const auto common = [&](CLI::App* sub) {
    sub->add_option("fleet", fleet_file, "The fleet file (strata.fleet TSV)")->required();
    sub->add_option("--out", out, "The fleet's output folder (OUT)")->required();
    sub->add_option("--repo", repo, "The strata checkout whose Makefile runs `make map`")
        ->capture_default_str();
    sub->add_option("--bin", bin, "The folder of the strata tools")->capture_default_str();
  };
  const auto retry_option = [&](CLI::App* sub) {
    sub->add_option("--retry", retry, "failed: run again the rows whose last attempt failed")
        ->check(CLI::IsMember({"failed"}));
  };
  CLI::App* plan = app.add_subcommand("plan", "Write the local engine's makefile of rows to run");
  common(plan);
  retry_option(plan);
  plan->add_option("--makefile", makefile, "The makefile to write")->required();
  CLI::App* run_row = app.add_subcommand("run-row", "Run one row (a task of either engine)");
  common(run_row);
  run_row->add_option("--row", row, "The row's index in the fleet file (from 0)")->required();
  run_row->add_option("--engine", engine, "local or slurm")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->capture_default_str();
  CLI::App* submit = app.add_subcommand("submit", "Submit the rows to run to Slurm");
  common(submit);
  retry_option(submit);
  submit->add_option("--partition", partition, "Slurm partition (default: the cluster's)");
  submit->add_option("--wait", wait_s, "Wait up to this many seconds for the jobs to end")
      ->check(CLI::NonNegativeNumber);
  std::string building;
  CLI::App* merge = app.add_subcommand(
      "merge", "Merge a building's mapped rows into OUT/<building>/merged (either engine's task)");
  common(merge);
  merge->add_option("--building", building, "The building")->required();
  merge->add_option("--engine", engine, "local or slurm")
      ->check(CLI::IsMember({"local", "slurm"}))
      ->capture_default_str();
  CLI::App* status = app.add_subcommand(
      "status", "Print every row's and building merge's state; write OUT/fleet.json");
  common(status);
  CLI::App* wait = app.add_subcommand("wait", "Wait for the fleet's Slurm jobs to end");
  common(wait);
  wait->add_option("--timeout", timeout_s, "Seconds")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();

  int code = strata::cli::kExitOk;
  const int tool_code = tool.Run(argc, argv, [&] {
    const Context context = MakeContext(fleet_file, out, repo, bin);
    if (plan->parsed()) {
      const std::vector<size_t> rows = RowsToRun(CollectStatus(context, false), retry == "failed");
      WriteLocalMakefile(context, rows, SelfPath(), makefile);
      std::fprintf(stderr, "strata-fleet: %zu of %zu rows to run\n", rows.size(),
                   context.fleet.rows.size());
    } else if (run_row->parsed()) {
      code = RunRow(context, row, engine);
    } else if (merge->parsed()) {
      code = RunMerge(context, building, engine);
    } else if (submit->parsed()) {
      const std::vector<size_t> rows = RowsToRun(CollectStatus(context, true), retry == "failed");
      std::map<std::string, std::string> arrays;
      if (!rows.empty()) arrays = SubmitSlurm(context, rows, {partition, SelfPath()});
      const std::vector<std::string> merges =
          SubmitSlurmMerges(context, arrays, {partition, SelfPath()});
      if (rows.empty() && merges.empty()) {
        std::fprintf(stderr,
                     "strata-fleet: every row is done, queued or failed with the same "
                     "inputs, every building's merge current; nothing to submit\n");
      }
      if (wait_s > 0 && !WaitSlurm(context, wait_s)) {
        throw strata::Error("the fleet's Slurm jobs did not end within " + std::to_string(wait_s) +
                            " s");
      }
    } else if (status->parsed()) {
      const std::vector<RowStatus> rows = CollectStatus(context, true);
      const std::vector<MergeStatus> merges = CollectMergeStatus(context, rows, true);
      WriteStatus(context, rows, merges, stdout);
      for (const RowStatus& s : rows) {
        if (s.state != "done") code = strata::cli::kExitFailed;
      }
      for (const MergeStatus& m : merges) {
        if (m.state != "done" && m.state != "single" && m.state != "none") {
          code = strata::cli::kExitFailed;
        }
      }
    } else if (wait->parsed()) {
      if (!WaitSlurm(context, timeout_s)) {
        throw strata::Error("the fleet's Slurm jobs did not end within " +
                            std::to_string(timeout_s) + " s");
      }
    }
  });
  return tool_code != strata::cli::kExitOk ? tool_code : code;
}
