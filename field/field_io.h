// Writing fields: Directional's .rawfield, OBJ glyphs for viewers, and the JSON report.
// Every writer goes through write_atomically, so a failed run never leaves a half-written file.
#pragma once
#include "field/design.h"
#include <functional>
#include <iosfwd>
#include <string>

namespace qr {

// Writes `path` by calling `write` on a temporary beside it, then renaming. Throws InputError
// naming the path when it cannot be written (missing directory, read-only location).
void write_atomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// .rawfield: first line "N F", then per face (input order) 3N numbers: the N unit vectors,
// counterclockwise about the normal, representative first.
void write_rawfield(const std::string& path, const Frames& frames, const DirectionField& field);

// Reads a .rawfield back into per-face angles (the representative's angle in each face frame).
std::vector<double> read_rawfield(const std::string& path, const Frames& frames, int* N_out);

// OBJ with the field as line glyphs (`l` elements, N per face, scaled to the local edge length)
// in object "field", and each singularity as a small cross of lines in an object named by its
// index ("singularity_v17_+1/4").
void write_glyphs(const std::string& path, const TriMesh& mesh, const Frames& frames,
                  const DirectionField& field);

// "k/N" reduced ("1/4", "-1/2", "1", "0").
std::string index_string(int numerator, int N);

}  // namespace qr
