// Pictures of MuJoCo scenes without a display: MuJoCo's own renderer (mjr_*) in an OpenGL context made through
// EGL on Mesa's software rasteriser, and the image files the pictures go into (PNG, animated GIF).
//
//   render::Offscreen view(model);                       // one per thread; std::runtime_error if EGL fails
//   render::Image frame = view.Render(qpos, {cup_position}, "side");
//   std::string png = render::EncodePng(frame);          // the file's bytes
//
// The frame size is the model's offscreen buffer (<visual><global offwidth offheight>). EGL is initialised once
// per process with EGL_PLATFORM=surfaceless (set only if the environment does not set it already), so no X
// server or GPU is needed. Built when CMake finds EGL and OpenGL (Debian libegl-dev, libopengl-dev; Mesa's
// libegl-mesa0 and libgl1-mesa-dri at run time) and MuJoCo (MOEPS_WITH_RENDER); otherwise Available() is false
// and the constructor throws. This folder is part of the moeps executable and the tests, not of the installed
// libraries.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "moeps/rollouts/mujoco_env.h"

namespace moeps::render {

// 8-bit RGB, rows from the top.
struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // 3 * width * height
};

// A marker drawn into a picture without being part of the model (it has no physics): a flat upright cylinder
// (a disk for a small half_height) centred at position, e.g. a target region on a table.
struct Marker {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  double radius = 0.05, half_height = 0.001;  // m, > 0
  float rgba[4] = {0.1f, 0.8f, 0.1f, 0.6f};   // each in [0, 1]
};

// True if this build renders (MOEPS_WITH_RENDER).
bool Available();

class Offscreen {
 public:
  explicit Offscreen(std::shared_ptr<const MujocoModel> model);
  ~Offscreen();
  Offscreen(const Offscreen&) = delete;
  Offscreen& operator=(const Offscreen&) = delete;
  // The scene at positions qpos (nq entries) with the mocap bodies at mocap_pos (nmocap entries, or none: the
  // model's), seen from the named camera, with the markers drawn in (std::invalid_argument for an unknown
  // camera, wrong sizes or an invalid marker).
  Image Render(const Eigen::Ref<const Eigen::VectorXd>& qpos, const std::vector<Eigen::Vector3d>& mocap_pos,
               const std::string& camera, const std::vector<Marker>& markers = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Half the width and height (each pixel the mean of a 2 x 2 block; an odd last row or column is dropped).
Image Downscale2(const Image& image);
// The images side by side (the height of the tallest, the others padded with white below).
Image Strip(const std::vector<Image>& images);
// A PNG file's bytes (8-bit RGB, zlib compression, no filtering).
std::string EncodePng(const Image& image);
// An animated GIF's bytes, looping, delay_centiseconds per frame (all frames the first one's size; colours
// reduced to a fixed 6 x 7 x 6 palette).
std::string EncodeGif(const std::vector<Image>& frames, int delay_centiseconds);

}  // namespace moeps::render
