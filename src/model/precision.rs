//! A module's float parameters in double precision.
//!
//! burn keeps a tensor's float type with the tensor and does not promote in binary
//! operations, so a network evaluated in f64 needs f64 parameters and f64 inputs: the
//! scheduling reference path ([`crate::schedule::objective`]) casts the trained f32 weights
//! once per session, which evaluates the same function with f64 rounding.

use burn::module::{Module, ModuleMapper, Param};
use burn::tensor::{FloatDType, Tensor};

struct Cast(FloatDType);

impl ModuleMapper for Cast {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let dtype = self.0;
        param.map(|t| t.cast(dtype))
    }
}

/// `module` with every float parameter cast to f64 (parameter ids kept).
pub fn in_f64<M: Module>(module: M) -> M {
    module.map(&mut Cast(FloatDType::F64))
}
