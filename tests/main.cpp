// The Catch2 main, alone in its translation unit (it is the slow part of catch.hpp).
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>

#include "athletes/numerics/blas.hpp"

// Tests run with the BLAS kernels the commands use (see blas.hpp).
static const bool blas_kernels_selected = (athletes::select_blas_kernels(), true);
