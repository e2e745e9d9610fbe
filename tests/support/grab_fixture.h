// GRAB cases for the reader's tests: tests/reference/twin_grab.py makes a random sequence in GRAB's
// pickled layout, its meshes, a random SMPL-X model and the expected results; the shipped
// scripts/grab_flatten.py flattens it, as a user would.
#pragma once

#include <string>
#include <vector>

#include "body/smplx_loader.h"
#include "nn/safetensors.h"
#include "support/commands.h"

namespace hoidini::test {

struct GrabCase {
  std::string dir;       // the twin's folder
  std::string id;        // "s1/<object>_<intent>_1"
  std::string raw;       // the pickled GRAB file
  std::string flat_dir;  // the flattened folder; the sequence is flat_dir/<id>.npz
  nn::SafeTensorsFile expected;

  std::string flat() const { return flat_dir + "/" + id + ".npz"; }
  std::string mesh_dir() const { return dir + "/meshes"; }
  body::SmplxPaths smplx() const;
};

// twin_grab.py case <work dir>/<name> <args>, then grab_flatten.py raw -> flat.
GrabCase make_grab_case(const std::string& name, const std::string& object, const std::string& intent,
                        const std::vector<std::string>& args = {});

// /usr/bin/python3 <args> (paths relative to the repository's scripts/ and tests/reference/ must be
// given in full: see flatten_command and twin_command).
CommandResult run_python(const std::string& args);
std::string flatten_command(const std::string& src, const std::string& dst);
std::string twin_command(const std::string& args);

}  // namespace hoidini::test
