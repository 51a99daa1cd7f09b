// Fast DDS 2.9 itself frees an RTPSReader member with a mismatched size (AddressSanitizer
// "new-delete-type-mismatch" inside ~RTPSReader, not in our code), which aborts the sanitizer
// build (the debug preset). This hook, read by ASan at start-up and unused otherwise, turns off
// that one check for the DDS tests only; every other ASan check stays on.
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }
