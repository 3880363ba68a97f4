// Linked into every test executable: a test process that dies of a fatal signal (SIGSEGV,
// SIGBUS, SIGFPE, SIGILL, SIGABRT) first prints the signal and a backtrace of the crashing
// thread to stderr, so a crash in a CI log says where it happened. Sanitizer builds keep their
// own (better) reports. Uses only async-signal-safe calls after the first backtrace() call,
// which is made at start-up so that glibc loads libgcc before any crash.
#include <execinfo.h>
#include <signal.h>
#include <sys/prctl.h>
#include <ucontext.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <initializer_list>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define CORAL_CRASH_TRACE 0
#else
#define CORAL_CRASH_TRACE 1
#endif

namespace {

#if CORAL_CRASH_TRACE
void Write(const char* text) {
    const ssize_t ignored = ::write(STDERR_FILENO, text, std::strlen(text));
    (void)ignored;
}

void WriteHex(uintptr_t v) {
    char text[2 + 16 + 1] = "0x";
    for (int i = 0; i < 16; ++i) text[2 + i] = "0123456789abcdef"[(v >> (60 - 4 * i)) & 0xf];
    text[18] = 0;
    Write(text);
}

// The code address that faulted and the word at the stack pointer: when the fault is a call
// into freed or garbage memory (no unwind information there), that word is the caller's
// return address, which backtrace() cannot reach.
void WriteRegisters(void* context) {
#if defined(__x86_64__)
    const auto* uc = static_cast<const ucontext_t*>(context);
    const auto pc = static_cast<uintptr_t>(uc->uc_mcontext.gregs[REG_RIP]);
    const auto sp = static_cast<uintptr_t>(uc->uc_mcontext.gregs[REG_RSP]);
    Write("pc ");
    WriteHex(pc);
    Write(", sp ");
    WriteHex(sp);
    Write(", word at sp (a return address?):\n");
    void* word[1] = {*reinterpret_cast<void* const*>(sp)};
    ::backtrace_symbols_fd(word, 1, STDERR_FILENO);
#else
    (void)context;
#endif
}

void OnFatalSignal(int sig, siginfo_t* info, void* context) {
    Write("\n*** test process got fatal signal ");
    Write(sig == SIGSEGV   ? "SIGSEGV"
          : sig == SIGBUS  ? "SIGBUS"
          : sig == SIGFPE  ? "SIGFPE"
          : sig == SIGILL  ? "SIGILL"
          : sig == SIGABRT ? "SIGABRT"
                           : "?");
    char thread[17] = {0};
    ::prctl(PR_GET_NAME, thread);
    Write(" in thread \"");
    Write(thread);
    Write("\", fault address ");
    WriteHex(reinterpret_cast<uintptr_t>(info->si_addr));
    Write("\n");
    if (sig != SIGABRT) WriteRegisters(context);
    Write("backtrace (c++filt demangles):\n");
    void* frames[64];
    const int n = ::backtrace(frames, 64);
    ::backtrace_symbols_fd(frames, n, STDERR_FILENO);
    Write("*** end of backtrace\n");
    // Default action (core dump / death by the signal) so ctest still reports the signal.
    ::signal(sig, SIG_DFL);
    ::raise(sig);
}

struct InstallCrashTrace {
    InstallCrashTrace() {
        void* warm[1];
        ::backtrace(warm, 1);
        static char stack[64 * 1024];  // the main thread's: a trace even after a stack overflow
        stack_t ss{};
        ss.ss_sp = stack;
        ss.ss_size = sizeof(stack);
        ::sigaltstack(&ss, nullptr);
        struct sigaction sa {};
        sa.sa_sigaction = OnFatalSignal;
        sa.sa_flags = SA_SIGINFO | SA_ONSTACK | SA_RESETHAND;
        sigemptyset(&sa.sa_mask);
        for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) ::sigaction(sig, &sa, nullptr);
    }
};
const InstallCrashTrace kInstall;
#endif

}  // namespace
