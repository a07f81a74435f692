// SPDX-License-Identifier: BSD-3-Clause
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/common/progress.h>
#include <hmcl/localize/rawlog_source.h>
#include <hmcl/obs/CObservationFootContacts.h>
#include <hmcl/terrain/TerrainClassifier.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <mrpt/io/CFileGZOutputStream.h>
#include <mrpt/serialization/CArchive.h>

#include <iostream>

namespace hmcl::apps
{
int terrain_classify_main(int argc, char** argv)
{
  return run_program(
      "terrain-classify",
      [&]() -> int
      {
        TCLAP::CmdLine cmd(
            "terrain-classify: adds a CObservationTerrainClass (per-foot class "
            "probabilities) to every step of a rawlog that has a touchdown signal",
            ' ', "0.1");
        TCLAP::ValueArg<std::string> model("m", "model", "model.pt written by terrain-train", true,
                                           "", "FILE", cmd);
        TCLAP::ValueArg<std::string> in("i", "rawlog", "input rawlog", true, "", "FILE", cmd);
        TCLAP::ValueArg<std::string> out("o", "out", "output rawlog", true, "", "FILE", cmd);
        TCLAP::ValueArg<int> threads("t", "threads",
                                     "libtorch threads (default 0: libtorch's own choice)", false,
                                     0, "N", cmd);
        if (!cmd.parse(argc, argv)) return 2;
        if (threads.getValue() < 0) throw std::runtime_error("--threads must be >= 0");
        hmcl::terrain::TerrainClassifier clf(model.getValue(), threads.getValue());
        const auto steps = hmcl::localize::read_rawlog(in.getValue());
        mrpt::io::CFileGZOutputStream f;
        if (!f.open(out.getValue()))
          throw std::runtime_error("cannot write '" + out.getValue() + "'");
        auto arch = mrpt::serialization::archiveFrom(f);
        std::size_t classified = 0;
        hmcl::common::ProgressLine progress("terrain-classify", steps.size(), std::cerr);
        for (std::size_t k = 0; k < steps.size(); ++k)
        {
          progress.update(k);
          hmcl::localize::validate_step(steps[k], in.getValue(), k);
          if (auto fc = steps[k].sf->getObservationByClass<hmcl::obs::CObservationFootContacts>())
            if (auto tc = clf.classify(*fc))
            {
              steps[k].sf->insert(tc);
              ++classified;
            }
          if (steps[k].acts) arch << *steps[k].acts;
          arch << *steps[k].sf;
        }
        progress.finish();
        std::cout << "terrain-classify: " << classified << " of " << steps.size()
                  << " steps classified into " << clf.classes().size() << " classes; wrote "
                  << out.getValue() << "\n";
        return 0;
      });
}
}  // namespace hmcl::apps
