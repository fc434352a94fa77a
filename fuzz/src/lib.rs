//! The fuzz targets' shared code: [`loaders`] holds one function per loader of user input;
//! each target (fuzz_targets/*.rs) hands libFuzzer's bytes to one of them.
mod loaders;
pub use loaders::*;
