// Hydra-like composition: defaults lists, _self_, and every override form.
#include <catch2/catch.hpp>

#include "athletes/config/compose.hpp"
#include "athletes/config/error.hpp"
#include "athletes/config/yaml.hpp"
#include "support/helpers.hpp"

using namespace athletes::config;
using namespace athletes::testing;
using Catch::Matchers::Contains;

namespace {

struct Tree {
  std::filesystem::path root;
  Tree() : root(scratch_dir("compose") / "configs") {
    write_text(root / "env/cartpole.yaml", "type: CartPole-v1\nnum_envs: 8\n");
    write_text(root / "env/pendulum.yaml", "type: Pendulum-v1\nnum_envs: 4\n");
    write_text(root / "agent/ppo.yaml", "type: PPO\nlr: 0.001\nhidden: [64, 64]\n");
    write_text(root / "agent/actor/tanh.yaml", "activation: tanh\n");
    write_text(root / "runs/main.yaml",
               "defaults:\n  - env: cartpole\n  - agent: ppo\n\nseed: 1\nagent:\n  lr: 0.01\n");
    write_text(root / "runs/self_first.yaml",
               "defaults:\n  - _self_\n  - agent: ppo\nagent:\n  lr: 0.5\n");
    write_text(root / "runs/bad_group.yaml", "defaults:\n  - env: cartpol\n");
  }
  std::string file(const std::string& rel) const { return (root / rel).string(); }
};

const Node& get(const Node& n, const std::string& a, const std::string& b = "") {
  const Node* x = n.find(a);
  REQUIRE(x);
  if (b.empty()) return *x;
  const Node* y = x->find(b);
  REQUIRE(y);
  return *y;
}

std::string compose_error(const std::string& file, const std::vector<std::string>& overrides) {
  try {
    compose(file, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("defaults are merged in order with the file last", "[config][compose]") {
  Tree t;
  auto r = compose(t.file("runs/main.yaml"), {});
  CHECK(get(r.tree, "env", "type").text() == "CartPole-v1");
  CHECK(get(r.tree, "agent", "lr").text() == "0.01");  // the file wins over the group
  CHECK(get(r.tree, "agent", "type").text() == "PPO");
  CHECK(get(r.tree, "seed").text() == "1");
  CHECK(!r.tree.find("defaults"));
  CHECK(r.chosen == std::vector<std::string>{"env=cartpole", "agent=ppo"});
}

TEST_CASE("_self_ placed first lets the defaults win", "[config][compose]") {
  Tree t;
  auto r = compose(t.file("runs/self_first.yaml"), {});
  CHECK(get(r.tree, "agent", "lr").text() == "0.001");
}

TEST_CASE("overrides: set, add, force-add, delete, list index", "[config][compose]") {
  Tree t;
  auto r = compose(t.file("runs/main.yaml"),
                   {"agent.lr=3e-4", "+agent.extra=[1, 2]", "++seed=7", "~env.num_envs", "agent.hidden.1=32"});
  CHECK(get(r.tree, "agent", "lr").text() == "3e-4");
  CHECK(get(r.tree, "agent", "extra").items().size() == 2);
  CHECK(get(r.tree, "seed").text() == "7");
  CHECK(!get(r.tree, "env").find("num_envs"));
  CHECK(get(r.tree, "agent", "hidden").items()[1].text() == "32");
}

TEST_CASE("an unset key filled with + overrides is placed on the command line", "[config][compose][errors]") {
  Tree t;
  write_text(t.root / "runs/unset.yaml", "defaults:\n  - agent: ppo\nagent:\n  schedule: ~\n");
  auto r = compose(t.file("runs/unset.yaml"), {"+agent.schedule.from=1", "+agent.schedule.to=5"});
  const Node& schedule = get(r.tree, "agent", "schedule");
  REQUIRE(schedule.is_map());
  CHECK(schedule.find("to")->text() == "5");
  // What is found wrong with the mapping as a whole is pointed at the override that made it one.
  CHECK_THAT(schedule.mark().str(), Contains("<command line: +agent.schedule.from=1>"));
}

TEST_CASE("~key removes a written key before completion checks it, key=value sets after", "[config][compose]") {
  // A completion that refuses a key its component lacks and fills in a default, as the codec does.
  Tree t;
  auto complete = [](Node& tree) {
    Node& agent = *tree.find("agent");
    if (agent.find("lr")) throw ConfigError(agent.find("lr")->mark(), "agent.lr", "unknown key 'lr'");
    if (!agent.find("clip")) agent.set("clip", Node::scalar("0.2", Mark{}));
  };
  // runs/main.yaml writes agent.lr; the completion refuses it unless the deletion came first.
  auto r = compose(t.file("runs/main.yaml"), {"~agent.lr", "agent.clip=0.3"}, complete);
  CHECK(!get(r.tree, "agent").find("lr"));
  CHECK(get(r.tree, "agent", "clip").text() == "0.3");  // a key only the completion wrote, then set
  CHECK_THROWS_WITH(compose(t.file("runs/main.yaml"), {}, complete), Contains("unknown key 'lr'"));
  // A deletion of a key only the completion writes still runs after it (and so finds it).
  auto late = compose(t.file("runs/main.yaml"), {"~agent.lr", "~agent.clip"}, complete);
  CHECK(!get(late.tree, "agent").find("clip"));
}

TEST_CASE("group=option swaps a defaults entry, +group adds one, ~group removes one", "[config][compose]") {
  Tree t;
  auto r = compose(t.file("runs/main.yaml"), {"env=pendulum"});
  CHECK(get(r.tree, "env", "type").text() == "Pendulum-v1");
  CHECK(r.chosen[0] == "env=pendulum");
  auto nested = compose(t.file("runs/main.yaml"), {"+agent/actor=tanh"});
  CHECK(get(nested.tree, "agent", "actor").find("activation")->text() == "tanh");
  auto removed = compose(t.file("runs/main.yaml"), {"~env"});
  CHECK(!removed.tree.find("env"));
}

TEST_CASE("override errors name the key and suggest", "[config][compose][errors]") {
  Tree t;
  CHECK_THAT(compose_error(t.file("runs/main.yaml"), {"agent.lrr=1"}),
             Contains("agent.lrr") && Contains("no such key") && Contains("did you mean 'lr'?") && Contains("+agent.lrr"));
  CHECK_THAT(compose_error(t.file("runs/main.yaml"), {"+agent.lr=1"}), Contains("exists already"));
  CHECK_THAT(compose_error(t.file("runs/main.yaml"), {"~nothing.here"}), Contains("no such key"));
  CHECK_THAT(compose_error(t.file("runs/main.yaml"), {"agent.lr"}), Contains("key=value"));
  CHECK_THAT(compose_error(t.file("runs/main.yaml"), {"agent.lr=[1,"}), Contains("<command line: agent.lr=[1,>"));
  CHECK_THAT(compose_error(t.file("runs/main.yaml"), {"agent.hidden.9=1"}), Contains("list index out of range"));
  CHECK_THAT(compose_error(t.file("runs/bad_group.yaml"), {}),
             Contains("bad_group.yaml:2:10") && Contains("no config 'cartpol' in group 'env'") &&
                 Contains("did you mean 'cartpole'?") && Contains("available: ") && Contains("pendulum"));
  CHECK_THAT(compose_error(t.file("runs/nope.yaml"), {}), Contains("no such config file"));
}
