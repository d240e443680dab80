// What a stream may describe: the bounds of a camera, a gyroscope and their
// clocks that every parser checks (the protocol's hello and gyro batches, a
// recording's sensor.yaml and imu0/data.csv, the sender's options).  A value
// outside them is not a camera anyone has: it is refused with a message, never
// passed on to allocate, loop or divide by.
#pragma once

#include <array>
#include <cstdint>
#include <string>

namespace microsnap::net {

// Image sides, pixels.  4096 holds every camera microsnap is meant for (a phone
// video is 1920x1080, EuRoC 752x480) and bounds an undistortion map at ~100 MB.
inline constexpr int kMaxImageSide_px = 4096;
// Nominal rates, Hz.  Above these no sensor streams; a higher one is a typo or an attack.
inline constexpr double kMaxFrameRate_hz = 1000.0;
inline constexpr double kMaxGyroRate_hz = 10000.0;
// Below this a nominal rate is no stream (its period, 10 s, would be divided
// by and bridged over); a denormal rate would make the period infinite.
inline constexpr double kMinRate_hz = 0.1;
// One axis of an angular rate, rad/s: 100 rad/s is 16 turns a second, far past
// the 2000-4000 deg/s (35-70 rad/s) at which MEMS gyroscopes saturate.
inline constexpr double kMaxAngularRate_rad_s = 100.0;
// The time one gyro batch may span, first reading to last, ns.  41 readings
// (a full batch) at any rate from 41 Hz up fit; readings further apart go in
// separate batches.
inline constexpr std::int64_t kMaxGyroBatchSpan_ns = 1'000'000'000;
// The horizontal and vertical field of view a pinhole focal length may imply,
// degrees, and the pixel aspect fx/fy.
inline constexpr double kMinFieldOfView_deg = 1.0;
inline constexpr double kMaxFieldOfView_deg = 179.0;
inline constexpr double kMaxPixelAspect = 4.0;  // fx/fy in [1/4, 4]
// Radial-tangential coefficients: |k1|, |k2| and |p1|, |p2|.
inline constexpr double kMaxRadial = 10.0;
inline constexpr double kMaxTangential = 1.0;

// Why a pinhole camera is not one a device can be (empty when it can): sides
// in 1..kMaxImageSide_px, focal lengths giving a field of view in
// [kMinFieldOfView_deg, kMaxFieldOfView_deg] and a pixel aspect within
// kMaxPixelAspect, the principal point within half an image of the image, and
// (when `distortion` is given) coefficients within kMaxRadial/kMaxTangential.
// Non-finite values are refused too.  The message names the value at fault.
std::string cameraProblem(double width, double height, double fx, double fy, double cx, double cy,
                          const std::array<double, 4>* distortion = nullptr);

// Why a nominal rate is not one (empty when it is): finite, at least
// kMinRate_hz and at most `max_hz`.
std::string rateProblem(double rate_hz, double max_hz);

}  // namespace microsnap::net
