//! Code generation for hydrobond (draft).

// This crate alone may use `unsafe`: it calls the function pointers of JIT-compiled code
// and frees the JIT's code pages. Each unsafe block is small and carries a SAFETY comment.
#![allow(unsafe_code)]
#![deny(missing_docs)]

mod error;
#[cfg(test)]
mod fixtures;
mod interp;
mod jit;
mod layout;
mod lower;
mod model;
mod newton;
mod program;

pub use error::CodegenError;
pub use jit::OptLevel;
pub use layout::{Layout, Slot};
pub use model::{CompiledModel, ModelConfig, Workspace};
pub use newton::NewtonConfig;
pub use program::{
    Args, Backend, CompileConfig, CompiledFunction, FunctionId, Program, ProgramBuilder, Scratch,
    compile, compile_with,
};
