// The offscreen renderer (render/offscreen.h): EGL context, MuJoCo's renderer, pixel read-back.
#include <EGL/egl.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdlib>
#include <mutex>
#include <stdexcept>
#include <string>

#include "moeps/common/check.h"
#include "moeps/render/offscreen.h"

namespace moeps::render {

namespace {

std::string EglError(const char* step) {
  char code[16];
  std::snprintf(code, sizeof code, "0x%x", static_cast<unsigned>(eglGetError()));
  return std::string("offscreen rendering: ") + step + " failed (EGL error " + code +
         "; headless rendering needs Mesa's EGL: apt-get install libegl-mesa0 libgl1-mesa-dri)";
}

// The process's EGL display, initialised once (thread-safe).
EGLDisplay Display() {
  static std::once_flag once;
  static EGLDisplay display = EGL_NO_DISPLAY;
  static std::string error;
  std::call_once(once, [] {
    setenv("EGL_PLATFORM", "surfaceless", 0);  // no display server; an explicit setting is kept
    display = eglGetDisplay(EGL_DEFAULT_DISPLAY);
    EGLint major = 0, minor = 0;
    if (display == EGL_NO_DISPLAY || !eglInitialize(display, &major, &minor)) {
      error = EglError("eglInitialize");
      display = EGL_NO_DISPLAY;
    }
  });
  if (display == EGL_NO_DISPLAY) throw std::runtime_error(error);
  return display;
}

}  // namespace

bool Available() { return true; }

struct Offscreen::Impl {
  std::shared_ptr<const MujocoModel> model;
  EGLDisplay display = EGL_NO_DISPLAY;
  EGLSurface surface = EGL_NO_SURFACE;
  EGLContext context = EGL_NO_CONTEXT;
  mjData* data = nullptr;
  mjvScene scene;
  mjvCamera camera;
  mjvOption option;
  mjrContext gl;
  bool scene_made = false, gl_made = false;

  void MakeCurrent() {
    if (!eglMakeCurrent(display, surface, surface, context)) throw std::runtime_error(EglError("eglMakeCurrent"));
  }
  ~Impl() {
    if (context != EGL_NO_CONTEXT) {
      eglMakeCurrent(display, surface, surface, context);
      if (gl_made) mjr_freeContext(&gl);
      eglMakeCurrent(display, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      eglDestroyContext(display, context);
    }
    if (surface != EGL_NO_SURFACE) eglDestroySurface(display, surface);
    if (scene_made) mjv_freeScene(&scene);
    if (data) mj_deleteData(data);
  }
};

Offscreen::Offscreen(std::shared_ptr<const MujocoModel> model) : impl_(std::make_unique<Impl>()) {
  MOEPS_REQUIRE(model != nullptr, "model", "null", "must be a loaded model");
  Impl& s = *impl_;
  s.model = std::move(model);
  s.display = Display();
  const EGLint config_attributes[] = {EGL_SURFACE_TYPE,
                                      EGL_PBUFFER_BIT,
                                      EGL_RED_SIZE,
                                      8,
                                      EGL_GREEN_SIZE,
                                      8,
                                      EGL_BLUE_SIZE,
                                      8,
                                      EGL_ALPHA_SIZE,
                                      8,
                                      EGL_DEPTH_SIZE,
                                      24,
                                      EGL_RENDERABLE_TYPE,
                                      EGL_OPENGL_BIT,
                                      EGL_NONE};
  EGLConfig config;
  EGLint count = 0;
  if (!eglChooseConfig(s.display, config_attributes, &config, 1, &count) || count < 1)
    throw std::runtime_error(EglError("eglChooseConfig (RGBA8, depth 24, pbuffer, OpenGL)"));
  // MuJoCo draws into its own offscreen framebuffer; the pbuffer only makes the context current.
  const EGLint pbuffer_attributes[] = {EGL_WIDTH, 16, EGL_HEIGHT, 16, EGL_NONE};
  s.surface = eglCreatePbufferSurface(s.display, config, pbuffer_attributes);
  if (s.surface == EGL_NO_SURFACE) throw std::runtime_error(EglError("eglCreatePbufferSurface"));
  if (!eglBindAPI(EGL_OPENGL_API)) throw std::runtime_error(EglError("eglBindAPI(OpenGL)"));
  s.context = eglCreateContext(s.display, config, EGL_NO_CONTEXT, nullptr);
  if (s.context == EGL_NO_CONTEXT) throw std::runtime_error(EglError("eglCreateContext"));
  s.MakeCurrent();
  const mjModel* m = s.model->raw();
  s.data = mj_makeData(m);
  mjv_defaultScene(&s.scene);
  mjv_defaultCamera(&s.camera);
  mjv_defaultOption(&s.option);
  mjr_defaultContext(&s.gl);
  mjv_makeScene(m, &s.scene, 2000);
  s.scene_made = true;
  mjr_makeContext(m, &s.gl, mjFONTSCALE_100);
  s.gl_made = true;
  mjr_setBuffer(mjFB_OFFSCREEN, &s.gl);
  if (s.gl.currentBuffer != mjFB_OFFSCREEN) throw std::runtime_error("offscreen rendering: no offscreen framebuffer");
}

Offscreen::~Offscreen() = default;

Image Offscreen::Render(const Eigen::Ref<const Eigen::VectorXd>& qpos, const std::vector<Eigen::Vector3d>& mocap_pos,
                        const std::string& camera, const std::vector<Marker>& markers) {
  Impl& s = *impl_;
  const mjModel* m = s.model->raw();
  MOEPS_REQUIRE(qpos.size() == m->nq, "qpos.size()", qpos.size(), "must be the model's nq = " + std::to_string(m->nq));
  MOEPS_REQUIRE(mocap_pos.empty() || static_cast<int>(mocap_pos.size()) == m->nmocap, "mocap_pos.size()",
                mocap_pos.size(), "must be 0 or the model's nmocap = " + std::to_string(m->nmocap));
  for (std::size_t i = 0; i < markers.size(); ++i) {
    const Marker& mk = markers[i];
    const std::string field = "markers[" + std::to_string(i) + "]";
    MOEPS_REQUIRE(mk.position.allFinite(), field + ".position", "non-finite", "must be finite");
    MOEPS_REQUIRE(std::isfinite(mk.radius) && mk.radius > 0, field + ".radius", mk.radius, "must be finite and > 0");
    MOEPS_REQUIRE(std::isfinite(mk.half_height) && mk.half_height > 0, field + ".half_height", mk.half_height,
                  "must be finite and > 0");
    for (int k = 0; k < 4; ++k)
      MOEPS_REQUIRE(mk.rgba[k] >= 0.0f && mk.rgba[k] <= 1.0f, field + ".rgba[" + std::to_string(k) + "]", mk.rgba[k],
                    "must be in [0, 1]");
  }
  const int cam = mj_name2id(m, mjOBJ_CAMERA, camera.c_str());
  MOEPS_REQUIRE(cam >= 0, "camera", "'" + camera + "'", "is not a camera of the model");
  s.MakeCurrent();
  mj_resetData(m, s.data);
  for (int i = 0; i < m->nq; ++i) s.data->qpos[i] = qpos[i];
  for (std::size_t i = 0; i < mocap_pos.size(); ++i)
    for (int k = 0; k < 3; ++k) s.data->mocap_pos[3 * i + k] = mocap_pos[i][k];
  mj_forward(m, s.data);
  s.camera.type = mjCAMERA_FIXED;
  s.camera.fixedcamid = cam;
  mjv_updateScene(m, s.data, &s.option, nullptr, &s.camera, mjCAT_ALL, &s.scene);
  // The markers as extra decoration geoms after the model's (as many as the scene has room for).
  for (const Marker& mk : markers) {
    if (s.scene.ngeom >= s.scene.maxgeom) break;
    const mjtNum size[3] = {mk.radius, mk.half_height, 0};  // a cylinder's radius and half-height
    const mjtNum pos[3] = {mk.position.x(), mk.position.y(), mk.position.z()};
    const mjtNum mat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
    mjv_initGeom(&s.scene.geoms[s.scene.ngeom], mjGEOM_CYLINDER, size, pos, mat, mk.rgba);
    s.scene.geoms[s.scene.ngeom].category = mjCAT_DECOR;
    ++s.scene.ngeom;
  }
  const mjrRect viewport = {0, 0, s.gl.offWidth, s.gl.offHeight};
  mjr_render(viewport, &s.scene, &s.gl);
  Image out;
  out.width = viewport.width;
  out.height = viewport.height;
  std::vector<std::uint8_t> bottom_up(3 * static_cast<std::size_t>(out.width) * out.height);
  mjr_readPixels(bottom_up.data(), nullptr, viewport, &s.gl);
  out.rgb.resize(bottom_up.size());
  const std::size_t row = 3 * static_cast<std::size_t>(out.width);
  for (int y = 0; y < out.height; ++y)
    std::copy(bottom_up.begin() + (out.height - 1 - y) * row, bottom_up.begin() + (out.height - y) * row,
              out.rgb.begin() + y * row);
  return out;
}

}  // namespace moeps::render
