// renderer.hpp -- pictures of a MuJoCo simulation for the render extension
// (vmfer.env.render/1): MuJoCo's own OpenGL renderer (mjv_updateScene,
// mjr_render, mjr_readPixels on the mjFB_OFFSCREEN buffer) in a headless
// context from OSMesa, Mesa's software OpenGL.
//
// Nothing of it is needed until the first frame: libOSMesa.so.8 is opened
// with dlopen on first use (so the plugin has no link dependency on OpenGL
// and training never loads it), and each environment instance creates its
// own OpenGL context then, made current for each of its frames and freed by
// its destructor. A machine without OSMesa, or whose context MuJoCo refuses,
// gets Unsupported with what is missing, on that call and every later one.
//
// Drawing reads the simulation and writes nothing the task reads: the scene
// is built from mjData as it is (no mj_forward), so an episode steps
// identically with and without frames.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vmfer_mujoco {

/// The default and the largest frame side the MuJoCo tasks draw, in pixels.
inline constexpr uint32_t kDefaultFrameSize = 480;
inline constexpr uint32_t kMaxFrameSize = 2048;

/// Where the camera is: MuJoCo's free camera (metres, degrees).
struct Camera {
  /// Body whose subtree centre of mass the camera follows horizontally
  /// (x and y; the height stays lookat[2], so a hop shows as a hop); -1 for
  /// a camera that stays where it is. A following camera also moves the
  /// untextured floor planes and the world's lights with it, and draws a
  /// 1 m grid on the floor, so that the ground shows the motion.
  int track_body = -1;
  /// The point looked at (x and y replaced by the tracked body's).
  double lookat[3] = {0, 0, 0};
  double distance = 3.0;
  /// 90: looking along +y, with +x to the right of the picture.
  double azimuth = 90.0;
  double elevation = -20.0;
};

/// A sphere drawn into the picture only (e.g. the goal of reach).
struct Marker {
  double pos[3] = {0, 0, 0};
  double radius = 0.05;
  float rgba[4] = {0.2f, 0.9f, 0.2f, 0.5f};
};

class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer &) = delete;
  Renderer &operator=(const Renderer &) = delete;

  /// Draws the state in d into rgb (width * height * 3 bytes, RGB, top row
  /// first). The model's offscreen buffer (vis.global.offwidth, offheight;
  /// visual settings only) grows to the largest size asked for. Throws
  /// vmfer::sdk::Unsupported when the machine cannot render.
  void draw(mjModel *m, mjData *d, const Camera &camera,
            const std::vector<Marker> &markers, uint32_t width, uint32_t height,
            uint8_t *rgb);

 private:
  struct Gl;
  std::unique_ptr<Gl> gl_;
  std::string failure_;  // set once drawing failed; every later call says so
};

}  // namespace vmfer_mujoco
