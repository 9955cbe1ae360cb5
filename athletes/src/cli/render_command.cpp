// athletes render RUN_DIR -o FILE.gif [--episodes N] [--seed S] [--every K] [--size WxH]: an
// animated GIF of the saved policy's deterministic episodes. Episode i starts as `athletes eval`'s
// sub-environment i does (seed + i), so the pictures are of the episodes eval scores. Each frame
// shows the step, the return so far and the action.
#include <ATen/ATen.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "athletes/agent.hpp"
#include "athletes/build_context.hpp"
#include "athletes/environment.hpp"
#include "athletes/tools/gif_writer.hpp"
#include "athletes/render.hpp"
#include "athletes/run_config.hpp"
#include "athletes/training.hpp"
#include "commands.hpp"

namespace athletes::cli {
namespace {

std::string format_action(const at::Tensor& action) {
  const at::Tensor a = action.to(at::kCPU).to(at::kDouble).reshape({-1});
  if (!at::isFloatingType(action.scalar_type())) return "action " + std::to_string(a[0].item<std::int64_t>());
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(2);
  s << "action ";
  if (a.numel() > 1) s << "[";
  for (std::int64_t k = 0; k < a.numel(); ++k) s << (k ? ", " : "") << a[k].item<double>();
  if (a.numel() > 1) s << "]";
  return s.str();
}

std::string fixed(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.2f", x);
  return buffer;
}

std::span<const double> row(const at::Tensor& t) { return {t.data_ptr<double>(), static_cast<std::size_t>(t.numel())}; }

}  // namespace

RenderSummary render_episodes(const TrainedRun& trained, const std::filesystem::path& run_dir, const RenderRequest& request,
                              const std::vector<std::string>& plugins) {
  // One sub-environment, the registered time limit (as eval).
  LoadedRun render_run =
      load_run((run_dir / "config.yaml").string(), {"env.max_episode_steps=null", "env.num_envs=1"}, plugins);
  BuildContext ctx = trained.session->context().child("render");
  auto environment = render_run.config.env.build(ctx);
  Environment& env = *environment;
  const EnvironmentSpec& spec = env.spec();
  RenderableEnvironment& drawable = renderable(env);
  const RenderInfo info = drawable.render_info();
  auto renderer = drawable.make_renderer(request.size);
  // GIF delays are in hundredths of a second and viewers slow anything under 2 down: a frame
  // every K steps keeps the animation at the environment's speed (at most 50 frames a second).
  const std::int64_t every = request.every ? *request.every : std::max<std::int64_t>(1, std::ceil(info.fps / 50.0 - 1e-9));
  const int delay = std::max(2, static_cast<int>(std::lround(100.0 * static_cast<double>(every) / info.fps)));
  GifWriter gif(request.output, renderer->size().width, renderer->size().height);
  Agent& agent = trained.session->agent();

  RenderSummary summary;
  summary.every = every;
  RgbImage frame;
  const std::int64_t inputs = spec.action_space.is_discrete() ? 1 : spec.action_space.flat_size();
  for (std::int64_t episode = 0; episode < request.episodes; ++episode) {
    StepResult r = env.reset(request.seed + static_cast<std::uint64_t>(episode));
    if (!r.state.defined()) throw std::invalid_argument(spec.id + " gives no generalised state to draw");
    const std::string title = spec.id + " - episode " + std::to_string(episode + 1) + " of " + std::to_string(request.episodes);
    at::Tensor state = r.state[0].to(at::kDouble).contiguous();
    at::Tensor input = at::zeros({inputs}, at::kDouble);
    renderer->draw(row(state), row(input), frame);
    draw_caption(frame, {title, "step 0", "return 0.00", "action -"});
    gif.add_frame(frame, delay);
    int frames = 1;
    double episode_return = 0;
    for (std::int64_t t = 1;; ++t) {
      set_acting_policy(env, agent.actor());
      const at::Tensor action = agent.act_deterministic(r.observation);
      r = env.step(action);
      episode_return += r.reward[0].item<double>();
      const bool done = r.terminated[0].item<bool>() || r.truncated[0].item<bool>();
      if (t % every != 0 && !done) continue;
      state = (done ? r.final_state : r.state)[0].to(at::kDouble).contiguous();
      input = physical_input(spec, action).to(at::kCPU).to(at::kDouble).reshape({-1}).contiguous();
      renderer->draw(row(state), row(input), frame);
      draw_caption(frame, {title, "step " + std::to_string(t), "return " + fixed(episode_return), format_action(action)});
      gif.add_frame(frame, done ? 100 : delay);  // the last picture of an episode stays a second
      ++frames;
      if (done) {
        summary.episodes.push_back({episode_return, t, frames});
        break;
      }
    }
  }
  summary.frames = gif.close();
  summary.size = renderer->size();
  return summary;
}

void print_render_summary(const RenderSummary& s, const std::filesystem::path& output) {
  for (std::size_t i = 0; i < s.episodes.size(); ++i)
    std::cout << "episode " << i << ": return " << s.episodes[i].episode_return << " over " << s.episodes[i].length
              << " steps, " << s.episodes[i].frames << " frames\n";
  std::cout << "wrote " << output.string() << ": " << s.frames << " frames of " << s.size.width << " x " << s.size.height
            << ", one every " << s.every << " step(s)\n";
}

RenderSize parse_render_size(const std::string& text) {
  if (text.empty()) return {};
  int w = 0, h = 0;
  char x = 0, extra = 0;
  std::istringstream in(text);
  if (!(in >> w >> x >> h) || (x != 'x' && x != 'X') || (in >> extra) || w <= 0 || h <= 0)
    throw CLI::ValidationError("--size", "expected WIDTHxHEIGHT (e.g. 600x400), not '" + text + "'");
  return {w, h};
}

Command add_render(CLI::App& app, GlobalOptions& global) {
  auto* sub = app.add_subcommand("render", "Draw the saved policy's deterministic episodes as an animated GIF");
  struct Options {
    std::string run_dir, output, size;
    std::string checkpoint = "last";
    std::int64_t episodes = 1;
    std::uint64_t seed = 12345;
    std::optional<std::int64_t> every;
  };
  auto o = std::make_shared<Options>();
  sub->add_option("run_dir", o->run_dir, "Run directory")->required()->check(CLI::ExistingDirectory);
  sub->add_option("-o,--output", o->output, "The GIF to write")->required();
  sub->add_option("--episodes", o->episodes, "Number of episodes, one after another")->capture_default_str()->check(CLI::PositiveNumber);
  sub->add_option("--seed", o->seed, "Seed of the first episode (episode i: seed + i, as eval)")->capture_default_str();
  sub->add_option("--every", o->every, "Draw every K-th step (default: as many as keep at most 50 frames a second)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--size", o->size, "Picture size WIDTHxHEIGHT (default: Gymnasium's for the environment)");
  add_checkpoint_option(*sub, o->checkpoint);
  auto* g = &global;
  return {sub, [o, g] {
            const std::filesystem::path dir = o->run_dir;
            const RenderSize size = parse_render_size(o->size);
            const TrainedRun trained = load_trained_run(dir, g->plugins, o->checkpoint);
            const RenderSummary s = render_episodes(trained, dir, {o->output, o->episodes, o->seed, o->every, size}, g->plugins);
            print_render_summary(s, o->output);
            return int(kOk);
          }};
}

}  // namespace athletes::cli
