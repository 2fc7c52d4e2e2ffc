// renderer.cpp -- see renderer.hpp.
#include "renderer.hpp"

#include <dlfcn.h>

#include <vmfer/sdk/error.hpp>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace vmfer_mujoco {

namespace {

using vmfer::sdk::Unsupported;

// The part of OSMesa's C API (Mesa's GL/osmesa.h) used here. Declared here
// so that building the plugin needs no OpenGL headers and loading it no
// OpenGL library; the functions come from dlsym on the first frame.
struct osmesa_context;
using OSMesaContext = osmesa_context *;
using CreateContextExt = OSMesaContext (*)(unsigned format, int depth_bits,
                                           int stencil_bits, int accum_bits,
                                           OSMesaContext share);
using MakeCurrent = unsigned char (*)(OSMesaContext ctx, void *buffer,
                                      unsigned type, int width, int height);
using DestroyContext = void (*)(OSMesaContext ctx);
constexpr unsigned kOsmesaRgba = 0x1908;    // OSMESA_RGBA = GL_RGBA
constexpr unsigned kUnsignedByte = 0x1401;  // GL_UNSIGNED_BYTE
constexpr int kWindowSide = 16;  // OSMesa's own buffer; frames go elsewhere

struct OsMesa {
  CreateContextExt create = nullptr;
  MakeCurrent make_current = nullptr;
  DestroyContext destroy = nullptr;
  std::string error;  // why OSMesa cannot be used; "" when it can
};

/// libOSMesa, opened on first use and never closed (it holds LLVM's JIT).
/// RTLD_GLOBAL because MuJoCo's OpenGL loader looks for
/// OSMesaGetProcAddress among the process's global symbols first.
const OsMesa &osmesa() {
  static const OsMesa lib = [] {
    OsMesa l;
    void *h = nullptr;
    std::string why;
    for (const char *name : {"libOSMesa.so.8", "libOSMesa.so"}) {
      h = dlopen(name, RTLD_NOW | RTLD_GLOBAL);
      if (h) break;
      const char *e = dlerror();
      if (why.empty() && e) why = e;
    }
    if (!h) {
      l.error =
          "no offscreen OpenGL for MuJoCo's renderer: "
          "OSMesa (Mesa's software OpenGL, libOSMesa.so.8) cannot be loaded (" +
          why + "); on Debian or Ubuntu: apt-get install libosmesa6";
      return l;
    }
    l.create =
        reinterpret_cast<CreateContextExt>(dlsym(h, "OSMesaCreateContextExt"));
    l.make_current =
        reinterpret_cast<MakeCurrent>(dlsym(h, "OSMesaMakeCurrent"));
    l.destroy =
        reinterpret_cast<DestroyContext>(dlsym(h, "OSMesaDestroyContext"));
    if (!l.create || !l.make_current || !l.destroy)
      l.error =
          "the OSMesa library found lacks OSMesaCreateContextExt, "
          "OSMesaMakeCurrent or OSMesaDestroyContext";
    return l;
  }();
  return lib;
}

// MuJoCo reports a failure inside mjr_* and mjv_* through mju_user_error
// and, without a handler, ends the process. While the renderer calls
// MuJoCo, a handler keeps the message and jumps back to the guard, which
// returns it. Only MuJoCo's C frames lie between the two, so the jump skips
// no destructor.
thread_local std::jmp_buf *t_guard = nullptr;
thread_local char t_message[512];
void (*g_previous_handler)(const char *) = nullptr;

extern "C" void on_mujoco_error(const char *msg) {
  std::snprintf(t_message, sizeof t_message, "%s", msg ? msg : "(no message)");
  if (t_guard) std::longjmp(*t_guard, 1);
  // An error outside a guard (another thread's simulation): what MuJoCo
  // would have done without this handler.
  if (g_previous_handler) g_previous_handler(msg);
  std::fprintf(stderr, "MuJoCo error: %s\n", t_message);
  std::exit(EXIT_FAILURE);
}

/// Runs f, which calls MuJoCo and creates no object with a destructor.
/// Returns "" or MuJoCo's error message.
template <class F>
std::string guarded(const F &f) {
  std::jmp_buf here;
  g_previous_handler = mju_user_error;
  t_guard = &here;
  mju_user_error = &on_mujoco_error;
  if (setjmp(here) == 0) {
    f();
    mju_user_error = g_previous_handler;
    t_guard = nullptr;
    return std::string();
  }
  mju_user_error = g_previous_handler;
  t_guard = nullptr;
  return std::string(t_message);
}

constexpr double kGridHalfExtent = 8.0;                   // m around the camera
constexpr int kGridLines = 2 * int(kGridHalfExtent) + 1;  // per direction

}  // namespace

struct Renderer::Gl {
  OSMesaContext ctx = nullptr;
  unsigned char window[kWindowSide * kWindowSide * 4] = {};
  mjvScene scene;
  mjrContext con;
  mjvOption option;
  mjvCamera cam;
  bool scene_made = false;
  bool con_made = false;
  std::vector<uint8_t> bottom_up;  // mjr_readPixels' row order

  Gl() {
    mjv_defaultScene(&scene);
    mjr_defaultContext(&con);
    mjv_defaultOption(&option);
    mjv_defaultCamera(&cam);
  }
  ~Gl() {
    const OsMesa &os = osmesa();
    if (ctx && con_made &&
        os.make_current(ctx, window, kUnsignedByte, kWindowSide, kWindowSide))
      guarded([&] { mjr_freeContext(&con); });
    if (scene_made) mjv_freeScene(&scene);
    if (ctx) os.destroy(ctx);
  }
};

Renderer::Renderer() = default;
Renderer::~Renderer() = default;

namespace {

/// Moves what belongs to the ground with a following camera (cx, cy): the
/// untextured horizontal planes and the world's lights, then adds the grid.
void follow_ground(const mjModel *m, mjvScene &scn, double cx, double cy) {
  for (int i = 0; i < scn.ngeom; ++i) {
    mjvGeom &g = scn.geoms[i];
    if (g.objtype != mjOBJ_GEOM || g.type != mjGEOM_PLANE || g.texid >= 0)
      continue;
    if (m->geom_bodyid[g.objid] != 0 || g.mat[8] < 0.99f) continue;
    g.pos[0] = static_cast<float>(cx);
    g.pos[1] = static_cast<float>(cy);
  }
  // Scene lights: the headlight (when active), then the model's active
  // lights in order (mjv_makeLights).
  int j = m->vis.headlight.active ? 1 : 0;
  for (int i = 0; i < m->nlight && j < scn.nlight; ++i) {
    if (!m->light_active[i]) continue;
    mjvLight &l = scn.lights[j++];
    if (m->light_bodyid[i] != 0 || l.headlight) continue;
    l.pos[0] += static_cast<float>(cx);
    l.pos[1] += static_cast<float>(cy);
  }
  // A 1 m grid of thin dark strips just above z = 0 around the camera,
  // fading out with the distance from it.
  const mjtNum mat[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const double x0 = std::floor(cx) - kGridHalfExtent;
  const double y0 = std::floor(cy) - kGridHalfExtent;
  const auto fade = [](double offset) {
    const double f = std::min(1.0, std::abs(offset) / kGridHalfExtent);
    return static_cast<float>(0.6 * (1.0 - f * f));
  };
  for (int k = 0; k < kGridLines && scn.ngeom + 2 <= scn.maxgeom; ++k) {
    const float rgba_x[4] = {0.2f, 0.25f, 0.2f, fade(x0 + k - cx)};
    const mjtNum across[3] = {0.01, kGridHalfExtent, 0.001};
    const mjtNum at_x[3] = {x0 + k, cy, 0.001};
    mjv_initGeom(&scn.geoms[scn.ngeom++], mjGEOM_BOX, across, at_x, mat,
                 rgba_x);
    const float rgba_y[4] = {0.2f, 0.25f, 0.2f, fade(y0 + k - cy)};
    const mjtNum along[3] = {kGridHalfExtent, 0.01, 0.001};
    const mjtNum at_y[3] = {cx, y0 + k, 0.001};
    mjv_initGeom(&scn.geoms[scn.ngeom++], mjGEOM_BOX, along, at_y, mat, rgba_y);
  }
}

}  // namespace

void Renderer::draw(mjModel *m, mjData *d, const Camera &camera,
                    const std::vector<Marker> &markers, uint32_t width,
                    uint32_t height, uint8_t *rgb) {
  if (!failure_.empty()) throw Unsupported(failure_);
  const OsMesa &os = osmesa();
  if (!os.error.empty()) {
    failure_ = os.error;
    throw Unsupported(failure_);
  }
  const auto fail = [&](const std::string &why) {
    failure_ = "offscreen rendering failed: " + why;
    gl_.reset();
    throw Unsupported(failure_);
  };

  if (!gl_) {
    gl_ = std::make_unique<Gl>();
    gl_->ctx = os.create(kOsmesaRgba, 24, 8, 0, nullptr);
    if (!gl_->ctx) fail("OSMesa could not create an OpenGL context");
    Gl &g = *gl_;
    const int maxgeom = 2 * m->ngeom + 4 * kGridLines + 256;
    const std::string e = guarded([&] { mjv_makeScene(m, &g.scene, maxgeom); });
    if (!e.empty()) fail("mjv_makeScene: " + e);
    g.scene_made = true;
  }
  Gl &g = *gl_;
  if (!os.make_current(g.ctx, g.window, kUnsignedByte, kWindowSide,
                       kWindowSide))
    fail("OSMesa could not make its OpenGL context current");

  // The offscreen buffer: made on the first frame, remade larger when a
  // frame does not fit.
  const int w = static_cast<int>(width), h = static_cast<int>(height);
  if (!g.con_made || w > g.con.offWidth || h > g.con.offHeight) {
    if (g.con_made) {
      guarded([&] { mjr_freeContext(&g.con); });
      g.con_made = false;
    }
    m->vis.global.offwidth = std::max(m->vis.global.offwidth, w);
    m->vis.global.offheight = std::max(m->vis.global.offheight, h);
    const std::string e = guarded([&] {
      mjr_makeContext(m, &g.con, mjFONTSCALE_100);
      mjr_setBuffer(mjFB_OFFSCREEN, &g.con);
    });
    if (!e.empty()) fail("mjr_makeContext: " + e);
    g.con_made = true;
    if (g.con.currentBuffer != mjFB_OFFSCREEN)
      fail("MuJoCo's offscreen framebuffer is not available");
  }

  g.cam.type = mjCAMERA_FREE;
  for (int k = 0; k < 3; ++k) g.cam.lookat[k] = camera.lookat[k];
  if (camera.track_body >= 0 && camera.track_body < m->nbody) {
    g.cam.lookat[0] = d->subtree_com[3 * camera.track_body];
    g.cam.lookat[1] = d->subtree_com[3 * camera.track_body + 1];
  }
  g.cam.distance = camera.distance;
  g.cam.azimuth = camera.azimuth;
  g.cam.elevation = camera.elevation;

  const mjrRect viewport = {0, 0, w, h};
  g.bottom_up.resize(std::size_t(width) * height * 3);
  uint8_t *pixels = g.bottom_up.data();
  const std::string e = guarded([&] {
    mjv_updateScene(m, d, &g.option, nullptr, &g.cam, mjCAT_ALL, &g.scene);
    if (camera.track_body >= 0)
      follow_ground(m, g.scene, g.cam.lookat[0], g.cam.lookat[1]);
    for (const Marker &mk : markers) {
      if (g.scene.ngeom >= g.scene.maxgeom) break;
      const mjtNum size[3] = {mk.radius, mk.radius, mk.radius};
      mjv_initGeom(&g.scene.geoms[g.scene.ngeom++], mjGEOM_SPHERE, size, mk.pos,
                   nullptr, mk.rgba);
    }
    mjr_render(viewport, &g.scene, &g.con);
    mjr_readPixels(pixels, nullptr, viewport, &g.con);
  });
  if (!e.empty()) fail(e);
  const std::size_t row = std::size_t(width) * 3;
  for (uint32_t y = 0; y < height; ++y)
    std::memcpy(rgb + y * row, pixels + (height - 1 - y) * row, row);
}

}  // namespace vmfer_mujoco
