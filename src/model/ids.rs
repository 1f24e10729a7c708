//! Deterministic parameter ids.
//!
//! burn draws each `ParamId` at random and stores it in the weight file; numbering the
//! parameters in module order instead makes one seed give byte-identical checkpoints.

use burn::module::{Module, ModuleMapper, Param, ParamId};
use burn::tensor::Tensor;

struct Sequential {
    next: u64,
}

impl ModuleMapper for Sequential {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let (_, value, mapper) = param.consume();
        self.next += 1;
        Param::from_mapped_value(ParamId::from(self.next), value, mapper)
    }
}

/// Renumbers the parameters of `module` 1, 2, 3, … in traversal order.
pub fn with_sequential_ids<M: Module>(module: M) -> M {
    module.map(&mut Sequential { next: 0 })
}
