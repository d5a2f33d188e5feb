//! The validation layer is on in the tests whenever it is installed, and its messages reach them.

mod common;

#[test]
fn validation_layer_is_active_and_reports() {
    let Some(ev) = common::evaluator() else {
        return;
    };
    if !vkbrdf::vk::validation_layer_installed() {
        eprintln!(
            "VK_LAYER_KHRONOS_validation not installed (apt-get install vulkan-validationlayers): skipped"
        );
        return;
    }
    assert!(ev.gpu().validation_enabled());
    let msgs = ev.gpu().validation_self_test();
    assert!(
        msgs.iter()
            .any(|m| m.contains("00912") || m.to_lowercase().contains("size")),
        "the deliberately invalid call was not reported: {msgs:?}"
    );
}
