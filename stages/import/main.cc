// strata-import carmen|tum|icl|g2o|toro SOURCE --out DIR: a public recording as a Strata log, or
// a benchmark pose graph as a Strata pose-graph folder.
#include "common/cli.h"
#include "stages/import/import.h"

int main(int argc, char** argv) {
  strata::cli::Tool tool("strata-import",
                         "Converts a public recording (CARMEN laser log, TUM RGB-D or ICL-NUIM / "
                         "Redwood folder, ROS bag, rosbag2 or MCAP) into a Strata log, or a g2o / "
                         "TORO graph into a Strata "
                         "pose graph.");
  strata::import::Options options;
  CLI::App& app = tool.app();
  app.require_subcommand(1, 1);
  tool.AddOutOption(&options.out);

  strata::import::CarmenOptions& c = options.carmen;
  CLI::App* carmen = app.add_subcommand("carmen", "CARMEN log (.clf, .log, gzip or plain)");
  carmen->fallthrough();
  carmen->add_option("log", options.input, "CARMEN log file")->required();
  strata::import::CarmenOptionTable().AddFlags(*carmen, &c);
  strata::import::OdometryNoiseTable().AddFlags(*carmen, &c.noise);

  strata::import::RgbdOptions& r = options.rgbd;
  auto add_rgbd_options = [&r](CLI::App* sub) {
    sub->fallthrough();
    strata::import::RgbdOptionTable().AddFlags(*sub, &r);
  };
  CLI::App* tum =
      app.add_subcommand("tum", "TUM RGB-D folder (rgb.txt, depth.txt, groundtruth.txt)");
  tum->add_option("folder", options.input, "Dataset folder")->required();
  add_rgbd_options(tum);
  strata::import::TumOptionTable().AddFlags(*tum, &r);
  CLI::App* icl = app.add_subcommand(
      "icl", "ICL-NUIM / Redwood folder (associations.txt or rgbd.match, mm depth, poses)");
  icl->add_option("folder", options.input, "Dataset folder")->required();
  add_rgbd_options(icl);
  strata::import::IclOptionTable().AddFlags(*icl, &r);

  CLI::App* g2o = app.add_subcommand(
      "g2o", "g2o pose graph (VERTEX_SE2/EDGE_SE2, VERTEX_SE3:QUAT/EDGE_SE3:QUAT)");
  g2o->fallthrough();
  g2o->add_option("graph", options.input, "g2o file")->required();
  CLI::App* toro = app.add_subcommand("toro", "TORO 2D pose graph (VERTEX2/EDGE2)");
  toro->fallthrough();
  toro->add_option("graph", options.input, "TORO .graph file")->required();

  strata::import::BagOptions& b = options.bag;
  CLI::App* bag = app.add_subcommand(
      "bag", "ROS 1 bag, rosbag2 folder or .db3, or MCAP file (recognised from its bytes)");
  bag->fallthrough();
  bag->add_option("path", options.input, "The bag file or rosbag2 folder")->required();
  bag->add_flag("--list", b.list,
                "Print the topics, types, counts, stamps and compression, and which topics the "
                "import would use (no --out needed)");
  strata::import::BagOptionTable().AddFlags(*bag, &b);
  strata::import::CutOptions& cut = options.cut;
  CLI::App* cut_app = app.add_subcommand(
      "cut", "A strata log cut to a time window, its odometry re-based (start pose withheld)");
  cut_app->fallthrough();
  cut_app->add_option("log", options.input, "Strata log folder")->required();
  strata::import::CutWindowTable().AddFlags(*cut_app, &cut);
  cut_app
      ->add_option("--rebase", cut.rebase,
                   "x y yaw (m, m, rad): the window's first odometry pose becomes this")
      ->expected(3);
  strata::import::CutRandomRebaseTable().AddFlags(*cut_app, &cut);
  app.get_option("--out")->required(false);

  return tool.Run(argc, argv, [&] {
    options.source = app.get_subcommands().front()->get_name();
    strata::import::Run(options, tool.name());
  });
}
