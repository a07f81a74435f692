// SPDX-License-Identifier: BSD-3-Clause
#include <fcntl.h>
#include <hmcl/apps/apps.h>
#include <hmcl/apps/run_program.h>
#include <hmcl/common/ini.h>
#include <hmcl/terrain/training.h>
#include <mrpt/3rdparty/tclap/CmdLine.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <sstream>
#include <vector>

namespace hmcl::apps
{
namespace
{
/** Runs `terrain-train <args> --fold k` for every fold, `jobs` at a time, each child's
 *  output in OUT/fold<k>.log; throws naming the log of a fold that fails. */
void runFoldProcesses(const std::vector<std::string>& baseArgs, int nFolds, int jobs,
                      const std::string& outDir, std::ostream& log)
{
  std::map<pid_t, int> running;
  int next = 0, done = 0;
  const auto t0 = std::chrono::steady_clock::now();
  std::string failure;
  while ((next < nFolds && failure.empty()) || !running.empty())
  {
    while (next < nFolds && int(running.size()) < jobs && failure.empty())
    {
      std::vector<std::string> args = baseArgs;
      args.insert(args.end(), {"--fold", std::to_string(next)});
      const std::string logFile = outDir + "/fold" + std::to_string(next) + ".log";
      const pid_t pid = fork();
      if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
      if (pid == 0)
      {
        const int fd = open(logFile.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (fd >= 0)
        {
          dup2(fd, 1);
          dup2(fd, 2);
          close(fd);
        }
        std::vector<char*> argv;
        for (auto& a : args) argv.push_back(a.data());
        argv.push_back(nullptr);
        execv("/proc/self/exe", argv.data());
        _exit(127);
      }
      log << "fold " << next + 1 << "/" << nFolds << " started (process " << pid << ", log "
          << logFile << ")\n"
          << std::flush;
      running[pid] = next++;
    }
    int status = 0;
    const pid_t pid = wait(&status);
    if (pid < 0) break;
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const int k = it->second;
    running.erase(it);
    const std::string logFile = outDir + "/fold" + std::to_string(k) + ".log";
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    {
      if (failure.empty())
        failure = "fold " + std::to_string(k + 1) + " failed (status " + std::to_string(status) +
                  "), see " + logFile;
      continue;
    }
    ++done;
    std::ifstream lf(logFile);
    std::string line, last;
    while (std::getline(lf, line))
      if (line.rfind("fold " + std::to_string(k + 1) + ": network", 0) == 0) last = line;
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    log << (last.empty() ? "fold " + std::to_string(k + 1) + " done" : last) << "  [" << done << "/"
        << nFolds << " folds, " << std::fixed << std::setprecision(0) << el << " s, ETA "
        << el / done * (nFolds - done) << " s]\n"
        << std::flush;
  }
  if (!failure.empty()) throw std::runtime_error(failure);
}
}  // namespace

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
        TCLAP::ValueArg<int> jobs("j", "jobs",
                                  "folds trained at once, one process each (override [Training] "
                                  "jobs)",
                                  false, 0, "J", cmd);
        TCLAP::ValueArg<int> onlyFold("", "fold",
                                      "train only this fold (0-based) and write its "
                                      "OUT/fold<k>.result (used by --jobs)",
                                      false, -1, "K", cmd);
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
        if (jobs.getValue() > 0) o.jobs = jobs.getValue();
        if (onlyFold.getValue() >= 0)
        {
          const auto ds = hmcl::terrain::load_dataset(data.getValue());
          hmcl::terrain::train_fold(ds, o, onlyFold.getValue(), out.getValue(), std::cout);
          return 0;
        }
        std::cout << "terrain-train: config " << cfg.getValue() << ", dataset " << data.getValue()
                  << "\n";
        o.dumpToTextStream(std::cout);
        const auto ds = hmcl::terrain::load_dataset(data.getValue());
        std::cout << "Dataset: " << ds.samples.size() << " samples, " << ds.numChannels()
                  << " channels, " << ds.classes.size() << " classes\n";
        const int nFolds = hmcl::terrain::numFolds(o);
        hmcl::terrain::TTrainResult r;
        if (o.jobs > 1 && nFolds > 1)
        {
          // one process per fold: the same arguments, plus --fold k and its thread share
          std::vector<std::string> base(argv, argv + argc);
          base.insert(base.end(), {"--set", "Training.threads=" +
                                                std::to_string(std::max(1, o.threads / o.jobs))});
          std::error_code ec;
          std::filesystem::create_directories(out.getValue(), ec);
          runFoldProcesses(base, nFolds, std::min(o.jobs, nFolds), out.getValue(), std::cout);
          r = hmcl::terrain::finish_training(ds, o, out.getValue(), std::cout);
        }
        else
          r = hmcl::terrain::train_and_evaluate(ds, o, out.getValue(), std::cout);
        std::cout << std::fixed << std::setprecision(4) << "Network (" << o.preset << ", "
                  << r.parameters << " parameters): accuracy " << r.accuracy_mean << " +- "
                  << r.accuracy_std << " over " << r.folds.size()
                  << " test fold(s) (the checkpoint chosen on an inner validation split; "
                  << r.last_accuracy_mean << " +- " << r.last_accuracy_std
                  << " at the last epoch)\n"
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
