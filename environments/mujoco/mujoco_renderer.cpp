// MuJoCo environments drawn by MuJoCo's renderer (mjv scene, mjr OpenGL context) into an
// offscreen buffer of a software OSMesa context -- no display, no GPU. As Gymnasium's
// MujocoRenderer: the model's camera named "track" if it has one, else the task's default camera.
#include <GL/osmesa.h>
#include <dlfcn.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "environments/mujoco/mujoco_environment.hpp"

namespace athletes::mujoco {
namespace {

// OSMesa is opened when the first MuJoCo picture is made, not linked: with its LLVM rasteriser it
// is ~20 libraries that every `athletes` process (and every experiment's child) loaded at start
// for nothing (measured: ~0.1 s of a 1 s start-up). MuJoCo's own GL loader then finds it by
// OSMesaGetProcAddress in the global namespace.
struct OsMesa {
  decltype(&OSMesaCreateContextAttribs) create_context = nullptr;
  decltype(&OSMesaMakeCurrent) make_current = nullptr;
  decltype(&OSMesaDestroyContext) destroy_context = nullptr;

  static const OsMesa& get() {
    static const OsMesa library = open();
    return library;
  }

 private:
  static OsMesa open() {
    void* handle = nullptr;
    for (const char* name : {"libOSMesa.so.8", "libOSMesa.so"})
      if ((handle = dlopen(name, RTLD_NOW | RTLD_GLOBAL))) break;
    if (!handle)
      throw std::runtime_error(std::string("drawing a MuJoCo environment needs OSMesa (Debian: libosmesa6), which cannot be loaded: ") +
                               dlerror());
    OsMesa m;
    m.create_context = reinterpret_cast<decltype(m.create_context)>(dlsym(handle, "OSMesaCreateContextAttribs"));
    m.make_current = reinterpret_cast<decltype(m.make_current)>(dlsym(handle, "OSMesaMakeCurrent"));
    m.destroy_context = reinterpret_cast<decltype(m.destroy_context)>(dlsym(handle, "OSMesaDestroyContext"));
    if (!m.create_context || !m.make_current || !m.destroy_context)
      throw std::runtime_error("the OSMesa library loaded lacks OSMesaCreateContextAttribs, OSMesaMakeCurrent or OSMesaDestroyContext");
    return m;
  }
};

class MujocoRenderer final : public StateRenderer {
 public:
  MujocoRenderer(const mjModel& model, const CameraConfig& camera, RenderSize size) : size_(size) {
    if (size_.width <= 0 || size_.height <= 0 || size_.width > 4096 || size_.height > 4096)
      throw std::invalid_argument("a picture must be 1..4096 pixels a side, not " + std::to_string(size_.width) + " × " +
                                  std::to_string(size_.height));
    const int attributes[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 8,
                              OSMESA_PROFILE, OSMESA_COMPAT_PROFILE, 0};
    context_ = gl_library_.create_context(attributes, nullptr);
    if (!context_) throw std::runtime_error("OSMesa cannot make an offscreen OpenGL context");
    window_.resize(static_cast<std::size_t>(size_.width) * size_.height * 4);
    make_current();
    // An own copy of the model: its offscreen buffer must be at least the picture's size.
    model_ = mj_copyModel(nullptr, &model);
    model_->vis.global.offwidth = std::max(model_->vis.global.offwidth, size_.width);
    model_->vis.global.offheight = std::max(model_->vis.global.offheight, size_.height);
    data_ = mj_makeData(model_);
    mjv_defaultOption(&option_);
    mjv_defaultScene(&scene_);
    mjv_makeScene(model_, &scene_, 2000);
    mjr_defaultContext(&gl_);
    mjr_makeContext(model_, &gl_, mjFONTSCALE_100);
    mjr_setBuffer(mjFB_OFFSCREEN, &gl_);
    if (gl_.currentBuffer != mjFB_OFFSCREEN) throw std::runtime_error("MuJoCo's offscreen buffer is not available");

    mjv_defaultFreeCamera(model_, &camera_);
    if (const int track = mj_name2id(model_, mjOBJ_CAMERA, "track"); track >= 0) {
      camera_.type = mjCAMERA_FIXED;
      camera_.fixedcamid = track;
    } else {
      if (camera.distance > 0) camera_.distance = camera.distance;
      camera_.elevation = camera.elevation;
      camera_.azimuth = camera.azimuth;
      if (camera.track_body > 0) {
        camera_.type = mjCAMERA_TRACKING;
        camera_.trackbodyid = camera.track_body;
      }
    }
  }

  ~MujocoRenderer() override {
    make_current();
    mjr_freeContext(&gl_);
    mjv_freeScene(&scene_);
    mj_deleteData(data_);
    mj_deleteModel(model_);
    gl_library_.destroy_context(context_);
  }

  RenderSize size() const override { return size_; }

  void draw(std::span<const double> state, std::span<const double> input, RgbImage& out) override {
    const int nq = model_->nq, nv = model_->nv;
    if (state.size() != static_cast<std::size_t>(nq + nv))
      throw std::invalid_argument("a state of " + std::to_string(state.size()) + " values for a model with nq + nv = " +
                                  std::to_string(nq + nv));
    std::copy(state.begin(), state.begin() + nq, data_->qpos);
    std::copy(state.begin() + nq, state.end(), data_->qvel);
    for (int a = 0; a < model_->nu && a < static_cast<int>(input.size()); ++a) data_->ctrl[a] = input[a];
    mj_forward(model_, data_);
    make_current();
    const mjrRect viewport{0, 0, size_.width, size_.height};
    mjv_updateScene(model_, data_, &option_, nullptr, &camera_, mjCAT_ALL, &scene_);
    mjr_render(viewport, &scene_, &gl_);
    rgb_.resize(static_cast<std::size_t>(size_.width) * size_.height * 3);
    mjr_readPixels(rgb_.data(), nullptr, viewport, &gl_);
    out.resize(size_.width, size_.height);
    const std::size_t row = static_cast<std::size_t>(size_.width) * 3;
    for (int y = 0; y < size_.height; ++y)  // OpenGL's rows go bottom up
      std::copy_n(rgb_.data() + (size_.height - 1 - y) * row, row, out.pixels.data() + y * row);
  }

 private:
  void make_current() {
    if (!gl_library_.make_current(context_, window_.data(), GL_UNSIGNED_BYTE, size_.width, size_.height))
      throw std::runtime_error("OSMesa cannot make its context current");
  }

  const OsMesa& gl_library_ = OsMesa::get();
  RenderSize size_;
  OSMesaContext context_ = nullptr;
  std::vector<unsigned char> window_, rgb_;
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  mjvCamera camera_{};
  mjvOption option_{};
  mjvScene scene_{};
  mjrContext gl_{};
};

}  // namespace

RenderInfo MujocoEnvironment::render_info() const { return {{480, 480}, 1.0 / spec_.dt}; }

std::unique_ptr<StateRenderer> MujocoEnvironment::make_renderer(RenderSize size) const {
  if (size.width == 0 && size.height == 0) size = render_info().size;
  return std::make_unique<MujocoRenderer>(*model_, task_->camera(), size);
}

}  // namespace athletes::mujoco
