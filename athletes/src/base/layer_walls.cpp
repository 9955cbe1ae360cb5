// The walls of the component core, compiled with its own flags: were the core able to see the
// tools' headers (experiments, plots, GIFs, export), or the layers above it, this would not compile.
#if __has_include("athletes/tools/plot.hpp") || __has_include("athletes/tools/experiment.hpp")
#error "the component core sees athletes/tools/: only the command and the layers above may use them"
#endif
#if __has_include("environments/classic/classic_environment.hpp") || __has_include("algorithms/ppo/ppo.hpp")
#error "the component core sees the layers above it"
#endif
#if !__has_include("athletes/registry.hpp") || !__has_include("athletes/numerics/jet.hpp")
#error "the component core's view lost its own headers or the numerics"
#endif
