// Faults lose nothing: `binpick step`, `views`, `train` and `simulate` killed (SIGKILL) at
// random moments, 50 times each, leave the old or the new output, never a corrupt one, and the
// next run succeeds with the output of a run that was never killed.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "binpick/error.hpp"
#include "binpick/pipeline/step_state.hpp"
#include "binpick/planning/swept_volume_discriminator.hpp"
#include "test_paths.hpp"
#include "test_util.hpp"

namespace fs = std::filesystem;

namespace {

constexpr int kKills = 50;
constexpr int kCompleteRunEvery = 10;  // and after the last kill

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

// Every file under `dir` (relative path -> bytes).
std::map<std::string, std::string> snapshot(const fs::path& dir) {
  std::map<std::string, std::string> files;
  if (!fs::exists(dir)) return files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    if (e.is_regular_file()) files[fs::relative(e.path(), dir).string()] = read_bytes(e.path());
  return files;
}

// Files binpick's temporaries are named like (`.NAME.tmp-PID-N`), left in `dir`.
std::vector<std::string> temporaries(const fs::path& dir) {
  std::vector<std::string> found;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".tmp-") != std::string::npos) found.push_back(e.path().filename().string());
  return found;
}

struct Outcome {
  bool killed = false;
  int code = -1;  // the exit code when it finished first
};

// Runs binpick with `args` (output discarded) and SIGKILLs it after `delay` unless it ended first.
Outcome run_binpick(const std::vector<std::string>& args, std::chrono::microseconds delay) {
  std::vector<std::string> all{BINPICK_CLI};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, 1);
    ::dup2(null, 2);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  const auto deadline = std::chrono::steady_clock::now() + delay;
  int status = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    if (::waitpid(pid, &status, WNOHANG) == pid) return {false, WIFEXITED(status) ? WEXITSTATUS(status) : -1};
    std::this_thread::sleep_for(std::chrono::microseconds(500));
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return {false, WEXITSTATUS(status)};
  return {true, -1};
}

Outcome run_to_completion(const std::vector<std::string>& args) { return run_binpick(args, std::chrono::minutes(10)); }

// The loop: `prepare` puts the old output in place; a complete run (timed: T) gives the new one,
// which `record_new` keeps. Then until 50 runs were killed: `prepare`, a run killed at a moment
// uniform in [0, T) (one that ends first is a complete run, checked the same), `check` that what
// it left is old or new, and every tenth kill `run_next`: the run that follows a kill, to
// completion, and what it gave.
void kill_at_random(const std::vector<std::string>& args, const std::function<void()>& prepare,
                    const std::function<void()>& record_new, const std::function<void(int kill)>& check,
                    const std::function<void(int kill)>& run_next, std::uint64_t seed) {
  prepare();
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_to_completion(args).code, 0) << "the uninterrupted run failed";
  const auto full = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::steady_clock::now() - t0);
  record_new();
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<long> moment(0, static_cast<long>(full.count()));
  int killed = 0;
  for (int attempt = 0; killed < kKills && attempt < 4 * kKills; ++attempt) {
    prepare();
    const Outcome o = run_binpick(args, std::chrono::microseconds(moment(rng)));
    if (!o.killed) {
      EXPECT_EQ(o.code, 0) << "a run that was not killed failed";
    }
    check(killed);
    if (o.killed && ++killed % kCompleteRunEvery == 0) run_next(killed);
    if (::testing::Test::HasFailure()) return;
  }
  EXPECT_EQ(killed, kKills) << "runs ended before their moment (a complete run took " << full.count() << " us)";
}

const fs::path kCell = binpick::test::kDataDir / "cells" / "default.yaml";

}  // namespace

TEST(Faults, KilledViewsLeavesTheOldOrTheNewDatabase) {
  const binpick::test::TempDir dir;
  const auto out = dir.path() / "bracket.views";
  const std::vector<std::string> args{"views", "--cell", kCell.string(), "--out", out.string()};
  // The old database: another distance.
  ASSERT_EQ(run_to_completion({"views", "--cell", kCell.string(), "--distance", "0.7", "--out", out.string()}).code, 0);
  const std::string old_bytes = read_bytes(out);
  std::string new_bytes;
  kill_at_random(
      args, [&] { std::ofstream(out, std::ios::binary) << old_bytes; },
      [&] {
        new_bytes = read_bytes(out);
        ASSERT_NE(new_bytes, old_bytes);
      },
      [&](int k) {
        const std::string now = read_bytes(out);
        EXPECT_TRUE(now == old_bytes || now == new_bytes) << "kill " << k << ": a database that is neither";
      },
      [&](int k) {
        EXPECT_EQ(run_to_completion(args).code, 0) << "the run after kill " << k;
        EXPECT_EQ(read_bytes(out), new_bytes);
        EXPECT_EQ(temporaries(dir.path()), std::vector<std::string>{}) << "the temporaries of killed runs are removed";
      },
      1);
}

TEST(Faults, KilledSimulateLeavesTheOldOrTheNewSequence) {
  const binpick::test::TempDir dir;
  const auto out = dir.path() / "seq";
  const auto simulate = [&](const char* seed) {
    return std::vector<std::string>{"simulate", "--cell", kCell.string(), "--count", "3", "--picks", "1",
                                    "--seed", seed, "--force", "--out", out.string()};
  };
  ASSERT_EQ(run_to_completion(simulate("2")).code, 0);
  const auto old_files = snapshot(out);
  ASSERT_GE(old_files.size(), 8u);
  std::map<std::string, std::string> new_files;
  kill_at_random(
      simulate("1"),
      [&] {
        fs::remove_all(out);
        for (const auto& [name, bytes] : old_files) {
          fs::create_directories((out / name).parent_path());
          std::ofstream(out / name, std::ios::binary) << bytes;
        }
      },
      [&] {
        new_files = snapshot(out);
        ASSERT_NE(new_files, old_files);
      },
      [&](int k) {
        const auto now = snapshot(out);
        EXPECT_TRUE(now == old_files || now == new_files) << "kill " << k << ": a sequence folder that is neither";
      },
      [&](int k) {
        EXPECT_EQ(run_to_completion(simulate("1")).code, 0) << "the run after kill " << k;
        EXPECT_EQ(snapshot(out), new_files);
        EXPECT_EQ(temporaries(dir.path()), std::vector<std::string>{}) << "the temporaries of killed runs are removed";
      },
      2);
}

// The step commits its state last: killed before, the state is the old one and the step runs
// again from it; the report it wrote may be the new one already (the rerun writes the same).
TEST(Faults, KilledStepLeavesTheOldOrTheNewState) {
  const binpick::test::TempDir dir;
  const auto demo = binpick::test::kDataDir / "sequences" / "demo";
  const auto state = dir.path() / "state";
  const auto report = dir.path() / "STEP.json";
  // The demo cell with the default cell's robot: the step then also chooses a grasp and plans
  // the next view between recognizing and reporting.
  std::string cell_text = read_bytes(demo / "cell.yaml");
  cell_text.replace(cell_text.find("mesh: object.stl"), 16, "mesh: " + (demo / "object.stl").string());
  cell_text.replace(cell_text.find("object_collision.obj"), 20, (demo / "object_collision.obj").string());
  const std::string default_text = read_bytes(kCell);
  std::string robot = default_text.substr(default_text.find("\nrobot:"));
  robot = robot.substr(0, robot.find("\nview_planning:"));
  robot.replace(robot.find("../robots"), 9, (binpick::test::kDataDir / "robots").string());
  const auto cell = dir.path() / "cell.yaml";
  std::ofstream(cell) << cell_text << robot << "\n";
  const auto step = [&](int frame) {
    return std::vector<std::string>{"step", "--cell", cell.string(), "--state", state.string(),
                                    "--cloud", (demo / ("frame_00" + std::to_string(frame) + ".pcd")).string(),
                                    "--out", report.string()};
  };
  ASSERT_EQ(run_to_completion(step(0)).code, 0);
  const auto before = snapshot(state);  // the state after frame 0, its cached view database and the steps' lock
  ASSERT_EQ(before.size(), 3u);
  ASSERT_EQ(before.count("lock"), 1u);
  const auto state_file = binpick::pipeline::step_state_path(state);
  const std::string old_state = before.at("state.bin");
  std::string new_state;
  const auto report_step = [&]() -> int {
    if (!fs::exists(report)) return -1;
    std::ifstream in(report);
    return nlohmann::json::parse(in).at("step").get<int>();  // a torn report would throw here
  };
  kill_at_random(
      step(1),
      [&] {
        fs::remove_all(state);
        fs::remove(report);
        fs::create_directories(state);
        for (const auto& [name, bytes] : before) std::ofstream(state / name, std::ios::binary) << bytes;
      },
      [&] {
        new_state = read_bytes(state_file);
        ASSERT_NE(new_state, old_state);
        ASSERT_EQ(report_step(), 1);
      },
      [&](int k) {
        const std::string now = read_bytes(state_file);
        EXPECT_TRUE(now == old_state || now == new_state) << "kill " << k << ": a state that is neither";
        EXPECT_NO_THROW(binpick::pipeline::load_step_state(state)) << "kill " << k;
        int reported = -2;
        EXPECT_NO_THROW(reported = report_step()) << "kill " << k << ": a torn report";
        if (now == new_state) {
          EXPECT_EQ(reported, 1) << "kill " << k << ": the state was committed before the report";
        } else {
          EXPECT_TRUE(reported == -1 || reported == 1) << "kill " << k;
        }
      },
      [&](int k) {
        // The next run: frame 1 again from the old state, frame 2 after the new one.
        const bool committed = read_bytes(state_file) == new_state;
        EXPECT_EQ(run_to_completion(step(committed ? 2 : 1)).code, 0) << "the run after kill " << k;
        EXPECT_EQ(report_step(), committed ? 2 : 1);
        if (!committed) {
          EXPECT_EQ(read_bytes(state_file), new_state);
        }
        EXPECT_EQ(temporaries(state), std::vector<std::string>{}) << "the temporaries of killed runs are removed";
      },
      3);
}

// Trials are appended one by one as they are labelled: a kill keeps the whole ones.
TEST(Faults, KilledTrainKeepsWholeTrialsAndTheOldOrTheNewModel) {
  const binpick::test::TempDir dir;
  const auto trials = dir.path() / "trials.jsonl";
  const auto model = dir.path() / "model.json";
  std::vector<std::string> args{"train", "--cell", kCell.string(), "--trials", "6", "--count", "4", "--seed", "3",
                                      "--trials-file", trials.string(), "--out", model.string()};
  // The trials already there: some from the simulation, and the same features shifted and
  // labelled the other way, so that both classes are present.
  run_to_completion(args);
  auto samples = binpick::planning::load_training_set(trials);
  args[8] = "4";  // the killed runs collect new trials (seed 3's are there: a rerun is refused)
  ASSERT_GE(samples.size(), 6u);
  for (auto s : std::vector<binpick::planning::TrainingSample>(samples)) {
    s.success = !s.success;
    s.feature[0] += 0.5f;
    samples.push_back(s);
  }
  fs::remove(trials);
  binpick::planning::append_training_set(trials, samples);
  const std::string old_trials = read_bytes(trials);
  std::string new_model;
  const auto expect_whole_trials = [&](std::size_t at_most_new, int k) {
    std::vector<binpick::planning::TrainingSample> now;
    EXPECT_NO_THROW(now = binpick::planning::load_training_set(trials)) << "kill " << k;
    EXPECT_GE(now.size(), samples.size()) << "kill " << k;
    EXPECT_LE(now.size(), samples.size() + at_most_new) << "kill " << k;
    EXPECT_EQ(read_bytes(trials).compare(0, old_trials.size(), old_trials), 0) << "kill " << k << ": old trials changed";
  };
  kill_at_random(
      args,
      [&] {
        std::ofstream(trials, std::ios::binary) << old_trials;
        fs::remove(model);
      },
      [&] {
        new_model = read_bytes(model);
        ASSERT_EQ(binpick::planning::load_training_set(trials).size(), samples.size() + 6);
      },
      [&](int k) {
        expect_whole_trials(6, k);
        if (fs::exists(model)) {
          EXPECT_EQ(read_bytes(model), new_model) << "kill " << k << ": a model that is not the new one";
        }
      },
      [&](int k) {
        // The run after a kill: refused (exit 2) when the killed one had appended trials of its
        // seed (collected again, they would be duplicates), and training on the file then works.
        const bool kept = binpick::planning::load_training_set(trials).size() > samples.size();
        auto train_only = args;
        train_only.insert(train_only.begin() + 1, "--no-simulation");
        EXPECT_EQ(run_to_completion(args).code, kept ? 2 : 0) << "the run after kill " << k;
        if (kept) {
          EXPECT_EQ(run_to_completion(train_only).code, 0) << "training after kill " << k;
        }
        expect_whole_trials(12, k);
        EXPECT_NO_THROW(binpick::planning::SweptVolumeDiscriminator::load(model));
        EXPECT_EQ(temporaries(dir.path()), std::vector<std::string>{}) << "the temporaries of killed runs are removed";
      },
      4);
}
