// The walls of the numerics, compiled with their own flags: products, kernels, jets and set-up
// stand on the config's types alone, so were they able to see the component core, this would not
// compile.
#if __has_include("athletes/registry.hpp") || __has_include("athletes/tensor_map.hpp") || __has_include("athletes/tools/plot.hpp")
#error "the numerics see the component core or the tools: they may include athletes/numerics/ and athletes/config/ only"
#endif
#if !__has_include("athletes/numerics/host_gemm.hpp") || !__has_include("athletes/config/types.hpp")
#error "the numerics' view lost its own headers or the config's"
#endif
