// Many videos onto one rig, or one video onto many rigs: a job list, each row an
// independent job that any engine may run by its index (docs/segments.md):
//
//   retarget batch jobs.csv              every row in turn, a line each and a final table
//   retarget batch jobs.csv --row K      row K only (GNU parallel, a Kubernetes index, ...)
//   retarget batch jobs.csv --status     the table of what is done, running nothing
//
// A list is CSV with the header "input,rig,output" (output may be left empty: beside the
// input) or YAML ({jobs: [{input: ..., rig: ..., output: ...}]}); relative paths are the
// list's folder's. Rows are restartable: an output that exists and was made by this row
// (its container says so: the same input, rig and configuration) is skipped; an unfinished
// one (a run killed before its rename) is redone.
#pragma once

#include <string>
#include <vector>

#include "app/config.h"

namespace retarget {

struct BatchRow {
  int index = 0;
  std::string input, rig, output;  // resolved
};

// ConfigError naming the file and line when the list is malformed.
std::vector<BatchRow> ReadBatchList(const std::string& path);

struct BatchRequest {
  std::string list;
  int row = -1;  // only this row; -1: all
  bool status_only = false;
  bool overwrite = false;  // redo outputs this batch did not make
  bool quiet = false;
  Config config;
};

// Runs the rows (a failed row does not stop the others); returns the exit code: 0 when
// every row asked for is done, 1 otherwise.
int RunBatch(const BatchRequest& request);

}  // namespace retarget
