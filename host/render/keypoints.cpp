#include "host/render/keypoints.h"

#include <cmath>

namespace hs {

ViewKeypoints projectKeypoints(const Camera& cam, const float* joints_hand, const float* depth) {
  ViewKeypoints k;
  for (int j = 0; j < HS_NUM_JOINTS; ++j) {
    const double p_hand[3] = {joints_hand[j * 3], joints_hand[j * 3 + 1], joints_hand[j * 3 + 2]};
    const std::array<double, 3> pc = cam.toCamera(p_hand);
    const bool front = pc[2] > 0;
    const std::array<double, 2> px =
        front ? cam.project(pc) : std::array<double, 2>{std::nan(""), std::nan("")};
    bool vis = false;
    if (depth && front && px[0] >= 0 && px[1] >= 0 && px[0] < cam.width && px[1] < cam.height) {
      const float z = depth[size_t(int(px[1])) * size_t(cam.width) + size_t(int(px[0]))];
      vis = !(double(z) < pc[2] - kKeypointVisibilityMarginMm);
    }
    k.camera[size_t(j)] = pc;
    k.pixel[size_t(j)] = px;
    k.in_front[size_t(j)] = front;
    k.visible[size_t(j)] = vis;
  }
  return k;
}

} // namespace hs
