//! Embedding: the renderer of `examples/renderer.rs` (its own device,
//! orient's sampling recorded into its command buffer between its own
//! writes and reads, several frames) under the Khronos validation layer
//! with synchronization validation: zero messages, results equal to the
//! reference backend.
#![cfg(feature = "gpu")]

#[path = "../examples/renderer.rs"]
mod renderer;

#[test]
fn renderer_frames_with_recorded_sampling() {
    let report = renderer::run(3, 100_000);
    assert!(
        report.messages.is_empty(),
        "validation messages:\n{}",
        report.messages.join("\n")
    );
    assert_eq!(report.frame_times.len(), 3);
    assert!(report.max_diff < 1e-5, "max diff {}", report.max_diff);
}
