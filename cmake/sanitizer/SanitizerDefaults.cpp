// Default options of the sanitizer runtimes, linked into every executable of a CORAL_SANITIZE
// build (cmake/CoralSanitize.cmake), so that `ctest`, coral-server run by hand and the fuzzers
// all run with them; ASAN_OPTIONS / LSAN_OPTIONS in the environment still override them.
// Each entry silences a defect of a Debian library, not of CORAL (docs/fuzzing.md):
//  - new_delete_type_mismatch: Fast DDS 2.9.1 deletes its StatisticsWriterImpl through a
//    pointer of another size in RTPSWriter::~RTPSWriter, whenever any DataWriter is deleted.
//    ASan can only turn this check off as a whole.
//  - leaks in libcrypto: Fast DDS 2.9.1's PKIDH::process_handshake_request does not free the
//    remote participant's X509 certificate (read with PEM_read_bio_X509) when the handshake
//    fails, for example for a revoked certificate (Security.ARevokedIdentityIsShutOut): about
//    3.4 KB per refused handshake, on the server and the refused participant alike. LeakSanitizer's
//    fast unwinder stops at libcrypto (built without frame pointers), so the leak's stack never
//    shows the Fast DDS frame and the suppression names the library. CORAL's own use of libcrypto
//    (server/MapAuthorizer.cpp, an X509_NAME per admin subject at start-up) holds every object
//    in a unique_ptr, so the suppression hides no leak of ours that a test could reach.
extern "C" {

const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }

const char* __lsan_default_suppressions() { return "leak:libcrypto.so\n"; }

}  // extern "C"
