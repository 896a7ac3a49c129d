#pragma once
// Every binpick command: its name, the program that runs it and its one-line summary. The
// `binpick` entry point reads it to list and dispatch the commands; each command reads its
// summary from it. A program links only what its commands need: binpick-vision does not load
// VTK (through PCL's recognition module) or MuJoCo.
#include <cstring>

namespace binpick::cli {

struct CommandInfo {
  const char* name;
  const char* program;
  const char* summary;
};

inline constexpr CommandInfo kCommands[] = {
    {"parts", "binpick-vision", "Write the parts zoo as binary STL files (metres)"},
    {"cell", "binpick-vision", "Check a cell file and write it out whole (every default shown), or print the parameters' reference"},
    {"views", "binpick-vision", "Build the ViewDatabase: partial views of the object with CVFH and CRH descriptors"},
    {"recognize", "binpick-vision", "First-trial recognition of one capture: segmentation, CVFH + CRH, ICP"},
    {"step", "binpick-vision",
     "One picking step: recognition (incremental after the first step), the grasp, the next sensor pose"},
    {"serve", "binpick-vision", "Picking steps for a robot controller: JSON requests on stdin, answers on stdout"},
    {"plan-view", "binpick-vision",
     "The sensor pose that sees the most of the bin (first trial) or of its occluded cells"},
    {"show", "binpick-vision", "One step in 3D: a self-contained HTML page of the capture, the objects, the grasp, the next view"},
    {"bench", "binpick-vision", "Time full against incremental recognition of a sequence's frames (medians, ratio)"},
    {"eval", "binpick-eval", "Recognize the frames of a recorded sequence and compare with its ground truth"},
    {"simulate", "binpick-sim", "Drop a pile in the simulated cell, then capture and pick, recording a sequence"},
    {"train", "binpick-sim", "Collect labelled grasp trials in simulation and train the grasp discriminator"},
    {"run", "binpick-sim",
     "The closed picking loop in simulation: view, capture, recognition, grasp, trial, until empty"},
};

/// The command of that name; nullptr when there is none.
inline const CommandInfo* find_command(const char* name) {
  for (const auto& c : kCommands)
    if (std::strcmp(c.name, name) == 0) return &c;
  return nullptr;
}

/// The summary of a command in the table (the commands' own files call it with their name).
inline const char* summary_of(const char* name) { return find_command(name)->summary; }

}  // namespace binpick::cli
