// Stand-ins for render/ in a build without the renderer (MOEPS_WITH_RENDER=OFF): Available() is false and
// everything else throws std::invalid_argument naming what is missing.
#include <string>

#include "moeps/common/check.h"
#include "moeps/render/offscreen.h"

namespace moeps::render {

namespace {
[[noreturn]] void NoRender(const std::string& what) {
  ThrowInvalid(what, "render",
               "this build of moeps has no offscreen renderer (needs MuJoCo, EGL and OpenGL: apt-get install "
               "libegl-dev libopengl-dev zlib1g-dev, then configure with MOEPS_WITH_RENDER=ON)");
}
}  // namespace

bool Available() { return false; }
struct Offscreen::Impl {};
Offscreen::Offscreen(std::shared_ptr<const MujocoModel>) { NoRender("render::Offscreen"); }
Offscreen::~Offscreen() = default;
Image Offscreen::Render(const Eigen::Ref<const Eigen::VectorXd>&, const std::vector<Eigen::Vector3d>&,
                        const std::string&, const std::vector<Marker>&) {
  NoRender("render::Offscreen");
}
Image Downscale2(const Image&) { NoRender("render::Downscale2"); }
Image Strip(const std::vector<Image>&) { NoRender("render::Strip"); }
std::string EncodePng(const Image&) { NoRender("render::EncodePng"); }
std::string EncodeGif(const std::vector<Image>&, int) { NoRender("render::EncodeGif"); }

}  // namespace moeps::render
