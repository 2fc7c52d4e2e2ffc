// mujoco_env.hpp -- what every MuJoCo task of this library shares: loading an
// MJCF model (the project's own, installed in mujoco-models/ beside the
// library, or a user's file given by the `model` parameter), the reset noise,
// the control loop and the complete state for save/load.
//
// Control loop of one environment step (Gymnasium v4 MujocoEnv):
//
//   ctrl = clip(action, ctrlrange)
//   repeat frame_skip times: mj_step(m, d)
//   mj_rnePostConstraint(m, d)     only when the observation reads cfrc_ext;
//                                  nothing else reads its outputs (no sensors)
//   dt = opt.timestep * frame_skip
//
// After mj_step, MuJoCo's derived quantities (xpos, xipos, cinert, cvel,
// qfrc_actuator) belong to the state at the start of the last physics step,
// not to the new qpos. Gymnasium reads them as they are; so do these tasks.
//
// Reset: mj_resetData; qpos = qpos0 + noise; qvel = 0 + noise; mj_forward.
//
// Every task offers the render extension (renderer.hpp): frames of the
// current state from the task's camera, drawn only when a host asks.
#pragma once

#include <mujoco/mujoco.h>

#include <vmfer/sdk/vmfer.hpp>

#include "renderer.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace vmfer_mujoco {

using namespace vmfer::sdk;

/// Folder of the library file (library_path without its last component).
inline std::string library_dir(const std::string &library_path) {
  const auto slash = library_path.find_last_of('/');
  return slash == std::string::npos ? std::string(".")
                                    : library_path.substr(0, slash);
}

/// The installed model of a task: <library dir>/mujoco-models/<file>.
inline std::string default_model_path(const std::string &library_path,
                                      const std::string &file) {
  return library_dir(library_path) + "/mujoco-models/" + file;
}

/// Owns an mjModel and its mjData.
class Simulation {
 public:
  /// Loads and compiles an MJCF file. Throws IoError with MuJoCo's own
  /// message and the file name when the file is missing or does not compile.
  Simulation(const std::string &task, const std::string &path) {
    char error[1024] = {0};
    m_ = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
    if (!m_)
      throw IoError(task + ": cannot load the MJCF model '" + path +
                    "': " + (error[0] ? error : "unknown MuJoCo error"));
    d_ = mj_makeData(m_);
    if (!d_) {
      mj_deleteModel(m_);
      throw Error(
          VMFER_ERROR_OUT_OF_MEMORY,
          task + ": MuJoCo could not allocate mjData for '" + path + "'");
    }
  }
  ~Simulation() {
    mj_deleteData(d_);
    mj_deleteModel(m_);
  }
  Simulation(const Simulation &) = delete;
  Simulation &operator=(const Simulation &) = delete;

  const mjModel *m() const { return m_; }
  mjData *d() const { return d_; }
  /// The model for the renderer, which sets its offscreen buffer size
  /// (vis.global: visual settings, which the physics never reads).
  mjModel *visual_model() const { return m_; }

 private:
  mjModel *m_ = nullptr;
  mjData *d_ = nullptr;
};

/// How the reset noise of one array is drawn (task-facts.md):
/// U(s) = uniform in [-s, s], N(s) = s * standard normal.
enum class Noise { kUniform, kNormal };

/// Settings every task reads from its parameters.
struct CommonSettings {
  std::string model_path;
  uint32_t frame_skip = 1;
  uint32_t max_episode_steps = 1000;
  double reset_noise_scale = 0.0;
  bool log_reward_terms = false;
};

/// The parameters every MuJoCo task has, with the task's defaults.
inline std::vector<Param> common_params(int64_t frame_skip,
                                        double reset_noise_scale) {
  return {string("model", "",
                 "MJCF file to load instead of the installed model (same "
                 "task logic); empty = the project's model"),
          integer("frame_skip", frame_skip,
                  "physics steps per environment step (dt = timestep * "
                  "frame_skip)")
              .range(1, 1000),
          integer("max_episode_steps", 1000,
                  "steps after which an episode is truncated")
              .at_least(1),
          real("reset_noise_scale", reset_noise_scale,
               "scale of the noise added to qpos0 and to the zero velocity "
               "at reset")
              .range(0, 10),
          boolean("log_reward_terms", false,
                  "report the reward terms (x_velocity, reward_forward, "
                  "reward_ctrl, reward_healthy) as host metrics every step")};
}

/// Base of every MuJoCo task: model, data, RNG, step counter, control loop.
/// A task supplies the observation, the reward, the termination and, when
/// its reward reads a lagged position, the position itself.
class MujocoEnv : public Env {
 public:
  MujocoEnv(const EnvContext &ctx, const std::string &task,
            const std::string &model_file)
      : host_(ctx.host),
        task_(task),
        settings_(read_common(ctx, model_file)),
        sim_(task, settings_.model_path),
        m_(sim_.m()),
        d_(sim_.d()) {
    if (m_->nu < 1)
      throw InvalidArgument(task + ": the model '" + settings_.model_path +
                            "' has no actuator");
    for (int i = 0; i < m_->nu; ++i) {
      if (!m_->actuator_ctrllimited[i])
        throw InvalidArgument(
            task + ": actuator " + std::to_string(i) + " of '" +
            settings_.model_path +
            "' is not ctrllimited; the action box needs finite bounds");
      low_.push_back(static_cast<float>(m_->actuator_ctrlrange[2 * i]));
      high_.push_back(static_cast<float>(m_->actuator_ctrlrange[2 * i + 1]));
    }
    dt_ = m_->opt.timestep * settings_.frame_skip;
  }

  EnvSpec spec() const override {
    return {obs_dim(), static_cast<uint32_t>(m_->nu),
            0,         settings_.max_episode_steps,
            low_,      high_};
  }

  void reset(uint64_t seed, float *obs) override {
    rng_.reseed(seed);
    mj_resetData(m_, d_);
    const double s = settings_.reset_noise_scale;
    for (int i = 0; i < m_->nq; ++i)
      d_->qpos[i] = m_->qpos0[i] + draw(qpos_noise_, s);
    for (int i = 0; i < m_->nv; ++i) d_->qvel[i] = draw(qvel_noise_, s);
    mj_forward(m_, d_);
    warnings_ = warning_count();
    t_ = 0;
    running_ = true;
    started_ = true;
    x_prev_ = position_x();
    after_reset();
    observe(obs);
  }

  vmfer_step_result_t step(const float *action, float *obs) override {
    if (!running_)
      throw InvalidState(task_ +
                         ": step() after the episode ended or before the "
                         "first reset(); call reset()");
    // ctrl = clip(action, ctrlrange): the ABI's box, and what MuJoCo's
    // ctrllimited clamping applies anyway. The costs use the clipped action.
    double sum_sq = 0.0;
    for (int i = 0; i < m_->nu; ++i) {
      const double a = std::clamp<double>(action[i], low_[i], high_[i]);
      d_->ctrl[i] = a;
      sum_sq += a * a;
    }
    // x_before is the position read after the previous step (or reset), as
    // Gymnasium reads it; kept rather than re-read so that load() (which
    // refreshes the derived quantities) does not change it.
    const double x_before = x_prev_;
    for (uint32_t k = 0; k < settings_.frame_skip; ++k) mj_step(m_, d_);
    if (needs_rne_post_constraint()) mj_rnePostConstraint(m_, d_);
    check_divergence();
    const double x_after = position_x();
    x_prev_ = x_after;
    Terms r = terms((x_after - x_before) / dt_, sum_sq);
    ++t_;
    observe(obs);
    if (settings_.log_reward_terms) {
      host_.metric("x_velocity", r.x_velocity);
      host_.metric("reward_forward", r.forward);
      host_.metric("reward_ctrl", -r.ctrl_cost);
      host_.metric("reward_healthy", r.healthy);
    }
    vmfer_step_result_t out{};
    out.reward = r.forward + r.healthy - r.ctrl_cost;
    out.terminated = r.terminated ? 1 : 0;
    out.truncated = t_ >= settings_.max_episode_steps ? 1 : 0;
    if (out.terminated || out.truncated) running_ = false;
    return out;
  }

  void save(StateWriter &w) const override {
    w.begin(task_, 1);
    w.value<int32_t>(m_->nq);
    w.value<int32_t>(m_->nv);
    w.value<int32_t>(m_->na);
    w.value<int32_t>(m_->nu);
    w.value<int32_t>(m_->nmocap);
    w.value(d_->time);
    w.bytes(d_->qpos, sizeof(mjtNum) * m_->nq);
    w.bytes(d_->qvel, sizeof(mjtNum) * m_->nv);
    w.bytes(d_->act, sizeof(mjtNum) * m_->na);
    w.bytes(d_->ctrl, sizeof(mjtNum) * m_->nu);
    w.bytes(d_->qacc_warmstart, sizeof(mjtNum) * m_->nv);
    w.bytes(d_->mocap_pos, sizeof(mjtNum) * 3 * m_->nmocap);
    w.bytes(d_->mocap_quat, sizeof(mjtNum) * 4 * m_->nmocap);
    w.value(t_);
    w.value(x_prev_);
    w.value<uint8_t>(running_ ? 1 : 0);
    w.value(rng_.state());
    save_task(w);
  }

  void load(StateReader &r) override {
    r.expect(task_, 1);
    const int32_t sizes[5] = {r.value<int32_t>(), r.value<int32_t>(),
                              r.value<int32_t>(), r.value<int32_t>(),
                              r.value<int32_t>()};
    if (sizes[0] != m_->nq || sizes[1] != m_->nv || sizes[2] != m_->na ||
        sizes[3] != m_->nu || sizes[4] != m_->nmocap)
      throw IoError(task_ +
                    ": the state was saved with a model of other sizes "
                    "(nq, nv, na, nu, nmocap)");
    r.value(d_->time);
    r.bytes(d_->qpos, sizeof(mjtNum) * m_->nq);
    r.bytes(d_->qvel, sizeof(mjtNum) * m_->nv);
    r.bytes(d_->act, sizeof(mjtNum) * m_->na);
    r.bytes(d_->ctrl, sizeof(mjtNum) * m_->nu);
    r.bytes(d_->qacc_warmstart, sizeof(mjtNum) * m_->nv);
    r.bytes(d_->mocap_pos, sizeof(mjtNum) * 3 * m_->nmocap);
    r.bytes(d_->mocap_quat, sizeof(mjtNum) * 4 * m_->nmocap);
    r.value(t_);
    r.value(x_prev_);
    running_ = r.value<uint8_t>() != 0;
    rng_.set_state(r.value<Rng::State>());
    load_task(r);
    // Derived quantities from the restored state; the next mj_step recomputes
    // them from qpos, qvel, act, ctrl and qacc_warmstart alone, so a loaded
    // instance continues bit-identically. mj_forward overwrites
    // qacc_warmstart with its own solution, so the saved one is put back.
    std::vector<mjtNum> warmstart(d_->qacc_warmstart,
                                  d_->qacc_warmstart + m_->nv);
    mj_forward(m_, d_);
    std::copy(warmstart.begin(), warmstart.end(), d_->qacc_warmstart);
    warnings_ = warning_count();
    started_ = true;
  }

  bool has_render() const override { return true; }
  vmfer_env_render_info_t render_info() const override {
    return {dt_, kDefaultFrameSize, kDefaultFrameSize, kMaxFrameSize,
            kMaxFrameSize};
  }
  void render(uint32_t width, uint32_t height, uint8_t *rgb) override {
    if (!started_)
      throw InvalidState(task_ + ": render() before the first reset()");
    renderer_.draw(sim_.visual_model(), d_, camera(), {}, width, height, rgb);
  }

 protected:
  /// One step's reward terms: reward = forward + healthy - ctrl_cost.
  struct Terms {
    double x_velocity = 0, forward = 0, healthy = 0, ctrl_cost = 0;
    bool terminated = false;
  };

  virtual uint32_t obs_dim() const = 0;
  virtual void observe(float *obs) const = 0;
  /// The x coordinate whose finite difference is the forward velocity.
  virtual double position_x() const { return d_->qpos[0]; }
  /// Reward terms from the x-velocity and sum(a^2) of the clipped action.
  virtual Terms terms(double x_velocity, double action_sq) const = 0;
  virtual bool needs_rne_post_constraint() const { return false; }
  virtual void after_reset() {}
  virtual void save_task(StateWriter &) const {}
  virtual void load_task(StateReader &) {}
  /// The task's camera: by default one that follows body 1 (the torso of
  /// every locomotion model) from the side.
  virtual Camera camera() const { return follow(1, 1.0, 4.0, -20.0); }

  /// A camera that follows `body` horizontally, looking at height z from
  /// distance metres at the given elevation (degrees), from the side.
  static Camera follow(int body, double z, double distance, double elevation) {
    Camera c;
    c.track_body = body;
    c.lookat[2] = z;
    c.distance = distance;
    c.elevation = elevation;
    return c;
  }

  /// Requires the model to have at least nq, nv (for a user's model).
  void require_sizes(int nq, int nv) const {
    if (m_->nq < nq || m_->nv < nv)
      throw InvalidArgument(task_ + ": the model '" + settings_.model_path +
                            "' has nq=" + std::to_string(m_->nq) +
                            ", nv=" + std::to_string(m_->nv) +
                            "; this task needs at least nq=" +
                            std::to_string(nq) + ", nv=" + std::to_string(nv));
  }
  /// Requires joint 0 to be a free joint (3-D tasks).
  void require_free_root() const {
    if (m_->njnt < 1 || m_->jnt_type[0] != mjJNT_FREE)
      throw InvalidArgument(task_ + ": the model '" + settings_.model_path +
                            "' must start with a free joint");
  }

  /// obs[k..] = float(src[0..n)), optionally clipped to [-c, c].
  static float *put(float *obs, const mjtNum *src, int n, double clip = 0) {
    for (int i = 0; i < n; ++i) {
      const double v = clip > 0 ? std::clamp(src[i], -clip, clip) : src[i];
      *obs++ = static_cast<float>(v);
    }
    return obs;
  }

  Host host_;
  std::string task_;
  CommonSettings settings_;
  Simulation sim_;
  const mjModel *m_;
  mjData *d_;
  std::vector<float> low_, high_;
  double dt_ = 0;
  Noise qpos_noise_ = Noise::kUniform;
  Noise qvel_noise_ = Noise::kUniform;
  Rng rng_;
  uint32_t t_ = 0;
  bool running_ = false;
  bool started_ = false;  // reset() or load() has given the state a meaning
  double x_prev_ = 0;

 private:
  static CommonSettings read_common(const EnvContext &ctx,
                                    const std::string &model_file) {
    CommonSettings s;
    s.model_path = ctx.params.string("model");
    if (s.model_path.empty())
      s.model_path = default_model_path(ctx.library_path, model_file);
    s.frame_skip = static_cast<uint32_t>(ctx.params.integer("frame_skip"));
    s.max_episode_steps =
        static_cast<uint32_t>(ctx.params.integer("max_episode_steps"));
    s.reset_noise_scale = ctx.params.real("reset_noise_scale");
    s.log_reward_terms = ctx.params.boolean("log_reward_terms");
    return s;
  }
  double draw(Noise kind, double s) {
    return kind == Noise::kUniform ? rng_.uniform(-s, s) : s * rng_.normal();
  }
  int64_t warning_count() const {
    return static_cast<int64_t>(d_->warning[mjWARN_BADQPOS].number) +
           d_->warning[mjWARN_BADQVEL].number +
           d_->warning[mjWARN_BADQACC].number;
  }
  /// MuJoCo resets mjData by itself when qpos, qvel or qacc become
  /// non-finite; a task would then continue from qpos0 without telling
  /// anyone. Report it as an error instead.
  void check_divergence() {
    const int64_t now = warning_count();
    if (now == warnings_) return;
    warnings_ = now;
    running_ = false;
    throw NotFinite(task_ + ": the simulation diverged at step " +
                    std::to_string(t_ + 1) +
                    " (MuJoCo found a non-finite qpos, qvel or qacc and "
                    "reset its data); call reset()");
  }
  int64_t warnings_ = 0;
  Renderer renderer_;
};

}  // namespace vmfer_mujoco
