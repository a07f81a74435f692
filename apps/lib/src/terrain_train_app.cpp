// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <hmcl/terrain/training.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>

#include <fstream>
#include <iomanip>
#include <iostream>

namespace hmcl::apps
{
int terrain_train_main(int argc, char** argv)
{
  return run_program(
      "terrain-train",
      [&]() -> int
      {
        TCLAP::CmdLine cmd(
            "terrain-train: cross-validates the terrain classifier network and an "
            "OpenCV baseline on a dataset, saves the model",
            ' ', "0.1");
        TCLAP::ValueArg<std::string> cfg("c", "config",
                                         "ini (config_ini/terrain_small.ini, ..._paper.ini)", true,
                                         "", "FILE", cmd);
        TCLAP::ValueArg<std::string> data("d", "dataset", "dataset directory (doc/dataset.md)",
                                          true, "", "DIR", cmd);
        TCLAP::ValueArg<std::string> out("o", "out-dir", "output directory", true, "", "DIR", cmd);
        TCLAP::ValueArg<int> folds("k", "folds", "override [Training] folds", false, 0, "K", cmd);
        TCLAP::ValueArg<int> maxEp("e", "max-epochs", "override [Training] max_epochs", false, 0,
                                   "E", cmd);
        TCLAP::ValueArg<unsigned> seed("s", "seed", "random seed (default 1)", false, 1, "S", cmd);
        TCLAP::MultiArg<std::string> set("", "set", "override an ini value (Section.key=value)",
                                         false, "Section.key=value", cmd);
        if (!cmd.parse(argc, argv)) return 2;
        const hmcl::common::IniFile ini(cfg.getValue(), set.getValue());
        hmcl::terrain::TTrainOptions o;
        o.loadFromConfigFile(ini);
        if (folds.getValue() > 0) o.folds = folds.getValue();
        if (maxEp.getValue() > 0)
        {
          o.max_epochs = maxEp.getValue();
          o.min_epochs = std::min(o.min_epochs, o.max_epochs);
        }
        o.seed = seed.getValue();
        std::cout << "terrain-train: config " << cfg.getValue() << ", dataset " << data.getValue()
                  << "\n";
        o.dumpToTextStream(std::cout);
        const auto ds = hmcl::terrain::load_dataset(data.getValue());
        std::cout << "Dataset: " << ds.samples.size() << " samples, " << ds.numChannels()
                  << " channels, " << ds.classes.size() << " classes\n";
        const auto r = hmcl::terrain::train_and_evaluate(ds, o, out.getValue(), std::cout);
        std::cout << std::fixed << std::setprecision(4) << "Network (" << o.preset << ", "
                  << r.parameters << " parameters): accuracy " << r.accuracy_mean << " +- "
                  << r.accuracy_std << " over " << r.folds.size() << " fold(s)\n"
                  << "OpenCV random trees on summary features: " << r.baseline_accuracy_mean
                  << " +- " << r.baseline_accuracy_std << "\n";
        std::ifstream conf(out.getValue() + "/confusion.txt");
        std::cout << conf.rdbuf();
        std::cout << "Wrote " << out.getValue()
                  << "/{model.pt, model.pt.ini, metrics.json, confusion.txt, confusion.png}\n";
        return 0;
      });
}
}  // namespace hmcl::apps
