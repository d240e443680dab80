// The bundled panorama through the virtual camera (app/simulation/), for the
// app-level tests that need true pinhole views.
#pragma once

#include "app/simulation/panorama_camera.h"

namespace microsnap::test {

// The bundled panorama seen by the default 640x480, 60-degree camera.
inline const app::PanoramaCamera& bundledPanorama() {
  static const app::PanoramaCamera pano = app::PanoramaCamera::load(
      MICROSNAP_TEST_PANORAMA, features::PinholeCamera::fromHorizontalFov(640, 480, 60.0));
  return pano;
}

}  // namespace microsnap::test
