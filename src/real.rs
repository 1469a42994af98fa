//! The two precisions every kernel comes in.

/// A floating-point element type orient computes in: `f32` or `f64`.
///
/// Sealed: orient's kernels exist in exactly these two precisions.
pub trait Real:
    Copy
    + Default
    + PartialEq
    + PartialOrd
    + std::fmt::Debug
    + bytemuck::Pod
    + Send
    + Sync
    + 'static
    + private::Sealed
{
    /// `true` for `f64`.
    const IS_F64: bool;
    /// Name of the type (`"f32"` or `"f64"`).
    const NAME: &'static str;
    /// A quiet NaN.
    const NAN: Self;
    /// Widens to `f64`.
    fn to_f64(self) -> f64;
    /// Narrows from `f64` (rounding to nearest for `f32`).
    fn from_f64(v: f64) -> Self;
    /// The CPU twin of `kernel` in this precision.
    #[doc(hidden)]
    fn twin(kernel: crate::Kernel) -> crate::kernel::ElementFn<Self>;
    /// The CPU twin of `kernel` over a block, element function inlined.
    #[doc(hidden)]
    fn block(kernel: crate::Kernel) -> crate::kernel::BlockFn<Self>;
    /// The fast CPU path of `kernel`, if it has one.
    #[doc(hidden)]
    fn fast(kernel: crate::Kernel) -> Option<crate::kernel::BlockFn<Self>>;
    /// The fast CPU path of `kernel` with tables, if it has one.
    #[doc(hidden)]
    fn fast_table(kernel: crate::Kernel) -> Option<crate::kernel::TableBlockFn<Self>>;
    /// The table twin of `kernel` in this precision (a placeholder that
    /// flags every element invalid for kernels without tables).
    #[doc(hidden)]
    fn table_twin(kernel: crate::Kernel) -> crate::kernel::TableFn<Self>;
}

mod private {
    pub trait Sealed {}
    impl Sealed for f32 {}
    impl Sealed for f64 {}
}

impl Real for f32 {
    const IS_F64: bool = false;
    const NAME: &'static str = "f32";
    const NAN: Self = f32::NAN;
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    fn twin(kernel: crate::Kernel) -> crate::kernel::ElementFn<Self> {
        kernel.spec().twin_f32
    }
    fn block(kernel: crate::Kernel) -> crate::kernel::BlockFn<Self> {
        kernel.spec().block_f32
    }
    fn fast(kernel: crate::Kernel) -> Option<crate::kernel::BlockFn<Self>> {
        crate::cpu::fast::block_f32(kernel)
    }
    fn fast_table(kernel: crate::Kernel) -> Option<crate::kernel::TableBlockFn<Self>> {
        crate::cpu::fast::table_block_f32(kernel)
    }
    fn table_twin(kernel: crate::Kernel) -> crate::kernel::TableFn<Self> {
        kernel
            .spec()
            .table_twins
            .map_or(crate::cpu::no_table_twin::<Self>, |t| t.0)
    }
}

impl Real for f64 {
    const IS_F64: bool = true;
    const NAME: &'static str = "f64";
    const NAN: Self = f64::NAN;
    fn to_f64(self) -> f64 {
        self
    }
    fn from_f64(v: f64) -> Self {
        v
    }
    fn twin(kernel: crate::Kernel) -> crate::kernel::ElementFn<Self> {
        kernel.spec().twin_f64
    }
    fn block(kernel: crate::Kernel) -> crate::kernel::BlockFn<Self> {
        kernel.spec().block_f64
    }
    fn fast(kernel: crate::Kernel) -> Option<crate::kernel::BlockFn<Self>> {
        crate::cpu::fast::block_f64(kernel)
    }
    fn fast_table(kernel: crate::Kernel) -> Option<crate::kernel::TableBlockFn<Self>> {
        crate::cpu::fast::table_block_f64(kernel)
    }
    fn table_twin(kernel: crate::Kernel) -> crate::kernel::TableFn<Self> {
        kernel
            .spec()
            .table_twins
            .map_or(crate::cpu::no_table_twin::<Self>, |t| t.1)
    }
}
