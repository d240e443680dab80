// U-SURF is upright: its descriptor is taken in the image's own axes, so a
// feature seen again with the camera rolled 30 degrees further has another
// descriptor and is not re-found (the thesis ignored roll).  Here the image is
// first turned about the optical axis by the estimate's roll, so that the
// world's up is the image's up, the features are found and described there,
// and their positions are mapped back into the camera's image.  Descriptors of
// one place then agree whatever the camera's roll.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "features/camera_model.h"
#include "features/usurf.h"

namespace microsnap::app {

// The camera's roll about its optical axis in the estimate camera-to-world:
// the angle r of R = Ry(yaw) Rx(pitch) Rz(r) (features::cameraToWorld), read
// from where the world's up falls in the image.  0 when the camera looks
// within about 6 degrees of straight up or down (up has no direction there).
double rollOf(const cv::Matx33d& cameraToWorld);

// U-SURF on `image` (CV_8UC1, the camera's) described in the frame turned by
// `roll_rad`: keypoints in the image's pixel coordinates, with descriptors of
// the unrolled view.  A keypoint whose descriptor window reaches beyond the
// image (the unrolled view's corners hold no picture) is dropped.  Below
// `minRoll_rad` in magnitude (and always when it is pi or more) the image is
// used as it is.  Returns whether the image was turned.
bool detectDerolled(features::Usurf& usurf, const cv::Mat& image,
                    const features::PinholeCamera& camera, double roll_rad, double minRoll_rad,
                    std::vector<cv::KeyPoint>& keypoints, cv::Mat& descriptors);

}  // namespace microsnap::app
