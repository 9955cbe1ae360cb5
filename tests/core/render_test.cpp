// Pictures: every registered environment drawn from its state, the GIF writer read back by
// giflib's decoder, and `athletes render` / `eval --render` end to end on trained policies.
#include <ATen/ATen.h>
#include <catch2/catch.hpp>
#include <gif_lib.h>

#include <regex>
#include <set>

#include "athletes/tools/gif_writer.hpp"
#include "athletes/registry.hpp"
#include "athletes/render.hpp"
#include "support/environments.hpp"
#include "support/helpers.hpp"

using namespace athletes;
using namespace athletes::testing;

namespace {

struct DecodedGif {
  int width = 0, height = 0;
  std::vector<RgbImage> frames;
  std::vector<int> delays;
};

DecodedGif decode(const std::filesystem::path& path) {
  int error = 0;
  GifFileType* gif = DGifOpenFileName(path.c_str(), &error);
  REQUIRE(gif != nullptr);
  REQUIRE(DGifSlurp(gif) == GIF_OK);
  DecodedGif out{gif->SWidth, gif->SHeight, {}, {}};
  // Each image is drawn over the picture so far (frames after the first hold what changed).
  RgbImage screen;
  screen.resize(gif->SWidth, gif->SHeight);
  for (int k = 0; k < gif->ImageCount; ++k) {
    const SavedImage& image = gif->SavedImages[k];
    const GifImageDesc& at = image.ImageDesc;
    const ColorMapObject* palette = at.ColorMap ? at.ColorMap : gif->SColorMap;
    REQUIRE(palette != nullptr);
    REQUIRE(at.Left + at.Width <= screen.width);
    REQUIRE(at.Top + at.Height <= screen.height);
    for (int y = 0; y < at.Height; ++y)
      for (int x = 0; x < at.Width; ++x) {
        const GifColorType c = palette->Colors[image.RasterBits[y * at.Width + x]];
        std::uint8_t* p = &screen.pixels[(static_cast<std::size_t>(at.Top + y) * screen.width + at.Left + x) * 3];
        p[0] = c.Red;
        p[1] = c.Green;
        p[2] = c.Blue;
      }
    out.frames.push_back(screen);
    GraphicsControlBlock control;
    out.delays.push_back(DGifSavedExtensionToGCB(gif, k, &control) == GIF_OK ? control.DelayTime : -1);
  }
  DGifCloseFile(gif, &error);
  return out;
}

std::size_t count_colours(const RgbImage& image) {
  std::set<std::uint32_t> colours;
  for (std::size_t i = 0; i + 2 < image.pixels.size(); i += 3)
    colours.insert((std::uint32_t{image.pixels[i]} << 16) | (std::uint32_t{image.pixels[i + 1]} << 8) | image.pixels[i + 2]);
  return colours.size();
}

std::size_t differing_pixels(const RgbImage& a, const RgbImage& b) {
  REQUIRE(a.pixels.size() == b.pixels.size());
  std::size_t n = 0;
  for (std::size_t i = 0; i < a.pixels.size(); i += 3)
    n += a.pixels[i] != b.pixels[i] || a.pixels[i + 1] != b.pixels[i + 1] || a.pixels[i + 2] != b.pixels[i + 2];
  return n;
}

std::span<const double> row(const at::Tensor& t) { return {t.data_ptr<double>(), static_cast<std::size_t>(t.numel())}; }

struct RenderedEpisode {
  double episode_return;
  std::int64_t length;
  int frames;
};

std::vector<RenderedEpisode> rendered_episodes(const std::string& output) {
  static const std::regex line(R"(episode (\d+): return (\S+) over (\d+) steps, (\d+) frames)");
  std::vector<RenderedEpisode> episodes;
  for (auto it = std::sregex_iterator(output.begin(), output.end(), line); it != std::sregex_iterator(); ++it)
    episodes.push_back({std::stod((*it)[2]), std::stoll((*it)[3]), std::stoi((*it)[4])});
  return episodes;
}

}  // namespace

TEST_CASE("every registered environment is drawn from its generalised state", "[render]") {
  for (const std::string& name : registry<Environment>().names()) {
    CAPTURE(name);
    // The wrappers draw the system they stand for.
    const bool wrapper = name == "Surrogate" || name == "Switch";
    auto env = make_env("type: " + name + (wrapper ? "\nreal: Pendulum-v1" : ""));
    RenderableEnvironment& drawable = renderable(*env);
    const RenderInfo info = drawable.render_info();
    CHECK(info.size.width > 0);
    CHECK(info.size.height > 0);
    CHECK(info.fps > 0);
    auto renderer = drawable.make_renderer({});
    CHECK(renderer->size().width == info.size.width);
    CHECK(renderer->size().height == info.size.height);

    const auto& spec = env->spec();
    StepResult r = env->reset(3);
    const at::Tensor first = r.state[0].to(at::kDouble).contiguous();
    // Far enough from the start that any system visibly moves: add a displacement to q.
    at::Tensor moved = first.clone();
    const auto n = static_cast<std::int64_t>(spec.coordinates.size());
    moved.slice(0, 0, n) += 0.5;
    const std::int64_t inputs = spec.action_space.is_discrete() ? 1 : spec.action_space.flat_size();
    const at::Tensor input = at::ones({inputs}, at::kDouble);
    RgbImage a, b;
    renderer->draw(row(first), row(input), a);
    renderer->draw(row(moved), row(input), b);
    REQUIRE(a.width == info.size.width);
    REQUIRE(a.height == info.size.height);
    REQUIRE(a.pixels.size() == static_cast<std::size_t>(a.width * a.height * 3));
    CHECK(count_colours(a) > 2);                        // a drawing, not a blank picture
    CHECK(differing_pixels(a, b) > a.width * a.height / 200);  // and it follows the state
    RgbImage again;
    renderer->draw(row(first), row(input), again);
    CHECK(differing_pixels(a, again) == 0);  // the same state, the same picture

    auto small = drawable.make_renderer({160, 120});
    RgbImage s;
    small->draw(row(first), row(input), s);
    CHECK(s.width == 160);
    CHECK(s.height == 120);
  }
}

TEST_CASE("the GIF writer's frames decode to the pictures and delays written", "[render]") {
  const auto dir = scratch_dir("gif-writer");
  std::vector<RgbImage> frames(3);
  for (int k = 0; k < 3; ++k) {
    frames[k].resize(64, 48);
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x) {
        std::uint8_t* p = &frames[k].pixels[(y * 64 + x) * 3];
        const bool inside = x >= 10 * k && x < 10 * k + 20 && y >= 10 && y < 30;  // a square that moves
        p[0] = inside ? 200 : 255;
        p[1] = inside ? 30 : 255;
        p[2] = inside ? 60 : 255;
      }
  }
  const auto path = dir / "squares.gif";
  {
    GifWriter gif(path, 64, 48);
    for (int k = 0; k < 3; ++k) gif.add_frame(frames[k], 4 + k);
    CHECK_FALSE(std::filesystem::exists(path));  // only once closed
    CHECK_THROWS_WITH(gif.add_frame(RgbImage{}, 4), Catch::Matchers::Contains("animation of 64 × 48"));
    CHECK(gif.close() == 3);
  }
  const DecodedGif d = decode(path);
  REQUIRE(d.frames.size() == 3);
  CHECK(d.width == 64);
  CHECK(d.height == 48);
  for (int k = 0; k < 3; ++k) {
    CHECK(d.delays[k] == 4 + k);
    CHECK(differing_pixels(d.frames[k], frames[k]) == 0);  // two colours survive exactly
  }
  // Dropped unclosed: nothing is left behind.
  { GifWriter abandoned(dir / "abandoned.gif", 8, 8); }
  CHECK_FALSE(std::filesystem::exists(dir / "abandoned.gif"));
  CHECK_FALSE(std::filesystem::exists(dir / "abandoned.gif.partial"));
  // The permissions of any file the user writes (giflib alone would make it owner-only).
  write_text(dir / "plain.txt", "x");
  CHECK(std::filesystem::status(path).permissions() == std::filesystem::status(dir / "plain.txt").permissions());
}

TEST_CASE("athletes render and eval --render draw a trained policy's episodes", "[render][cli]") {
  const std::string source = ATHLETES_SOURCE_DIR;
  struct Case {
    std::string recipe, steps, extra;
    int width, height;
  };
  for (const Case& c : {Case{"ppo/cartpole", "4096", "", 600, 400},
                        Case{"ppo/inverted_pendulum", "2048", " --every 2 --size 240x200", 240, 200}}) {
    CAPTURE(c.recipe);
    auto dir = scratch_dir("render-" + c.recipe.substr(4));
    auto train = run_command(cli() + " train " + source + "/configs/" + c.recipe + ".yaml runner.total_steps=" + c.steps +
                             " runner.report_every=" + c.steps + " runner.eval_episodes=0 --run-dir " + (dir / "run").string());
    INFO(train.output);
    REQUIRE(train.exit_code == 0);
    const auto gif = dir / "episodes.gif";
    auto rendered = run_command(cli() + " render " + (dir / "run").string() + " -o " + gif.string() +
                                " --episodes 2 --seed 77" + c.extra);
    INFO(rendered.output);
    REQUIRE(rendered.exit_code == 0);
    const auto episodes = rendered_episodes(rendered.output);
    REQUIRE(episodes.size() == 2);
    const std::int64_t every = c.extra.empty() ? 1 : 2;
    std::size_t expected = 0;
    for (const auto& e : episodes) {
      // The start, every K-th step and the last.
      CHECK(e.frames == 1 + e.length / every + (e.length % every != 0));
      expected += static_cast<std::size_t>(e.frames);
    }
    const DecodedGif d = decode(gif);
    CHECK(d.width == c.width);
    CHECK(d.height == c.height);
    REQUIRE(d.frames.size() == expected);
    // Frames change over an episode (the system moves, the caption counts).
    const std::size_t last_of_first = static_cast<std::size_t>(episodes[0].frames) - 1;
    CHECK(differing_pixels(d.frames[0], d.frames[last_of_first]) > 0);
    CHECK(d.delays[last_of_first] == 100);  // an episode's last picture stays a second

    // eval --render: the same episodes, so the same frames and the returns eval scores.
    const auto eval_gif = dir / "eval.gif";
    auto evaluated = run_command(cli() + " eval " + (dir / "run").string() + " --episodes 2 --seed 77 --render " +
                                 eval_gif.string() + (c.extra.empty() ? "" : " --render-size 240x200"));
    INFO(evaluated.output);
    REQUIRE(evaluated.exit_code == 0);
    const auto at = evaluated.output.find("return ");
    REQUIRE(at != std::string::npos);
    const double eval_mean = std::stod(evaluated.output.substr(at + 7));
    CHECK(eval_mean == Approx((episodes[0].episode_return + episodes[1].episode_return) / 2).epsilon(1e-6));
    const auto eval_episodes = rendered_episodes(evaluated.output);
    REQUIRE(eval_episodes.size() == 2);
    CHECK(eval_episodes[0].length == episodes[0].length);
    CHECK(eval_episodes[1].length == episodes[1].length);
    CHECK(std::filesystem::exists(eval_gif));
  }
}

TEST_CASE("athletes render refuses a bad picture size before drawing anything", "[render][cli]") {
  const auto dir = scratch_dir("render-bad");
  std::filesystem::create_directories(dir / "run");
  auto r = run_command(cli() + " render " + (dir / "run").string() + " -o " + (dir / "x.gif").string() + " --size 600by400");
  CHECK(r.exit_code == 2);
  CHECK_THAT(r.output, Catch::Matchers::Contains("WIDTHxHEIGHT"));
  CHECK_FALSE(std::filesystem::exists(dir / "x.gif"));
}
