// A dataset's object names (data::Sequence::object): a library object's name, or a mesh file
// relative to the dataset's folder (GRAB's meshes).
#pragma once

#include <string>

#include "generation_request.h"
#include "object_library.h"

namespace hoidini::cli {

// The mesh file an object name stands for. Throws Error when it is neither a library object nor a file.
std::string dataset_object_path(const api::ObjectLibrary& objects, const std::string& dataset_dir,
                                const std::string& object);
// The same as a generation request's object (a library name, or the file loaded).
api::ObjectRequest dataset_object(const api::ObjectLibrary& objects, const std::string& dataset_dir,
                                  const std::string& object);

}  // namespace hoidini::cli
