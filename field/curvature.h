// Principal curvature directions per face, by the per-face estimate of Rusinkiewicz (2004,
// "Estimating curvatures and their derivatives on triangle meshes"): the second fundamental form
// II of face f is the 2x2 symmetric matrix that best maps each edge vector e_i (in the face frame)
// to the difference of the vertex normals at its ends, II e_i = n(head) - n(tail), in the
// least-squares sense over the three edges. Vertex normals are area-weighted averages of the face
// normals. Its eigenvectors are the principal directions, its eigenvalues k1 >= k2.
// The per-face estimate is noisy (on a finely tessellated sphere it still finds an anisotropy), so
// it can be smoothed: the traceless part of II is the 2-direction z = (k1 - k2)/2 exp(2 i angle_max),
// averaged over each face and its edge neighbours (area-weighted, transported across the dual
// edges) `smoothing_rounds` times; noise cancels, consistent anisotropy stays.
#pragma once
#include "field/frames.h"
#include <vector>

namespace qr {

struct PrincipalCurvature {
  std::vector<double> k1, k2;       // per face, k1 >= k2
  std::vector<double> angle_max;    // per face: angle of the k1 direction in the face frame (frames.h)
};

PrincipalCurvature principal_curvature(const TriMesh& mesh, const Frames& frames, int smoothing_rounds = 0);

}  // namespace qr
