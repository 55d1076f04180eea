// Defaults for the sanitizer build (cmake -DOSSICLE_SANITIZE=address,undefined).
// CLN, under GiNaC, keeps a few bytes allocated at exit on purpose (static tables that
// are never freed); LeakSanitizer would report them in every program and fail the build
// step that runs the generator. GiNaC leaks a node when its evaluation throws while an
// expression is read ('Jp/0': power::eval(): division by zero, found by the model-file
// fuzzer); the engine reports that as an error of the model, and the leak is GiNaC's.
// Only those two libraries' leaks are suppressed, quietly
// (tests read the generator's stderr). Compiled into every executable that links the
// generator; without a sanitizer these functions are never called.
extern "C" {
const char* __lsan_default_suppressions();
const char* __lsan_default_options();
const char* __lsan_default_suppressions() { return "leak:libcln.so\nleak:libginac.so\n"; }
const char* __lsan_default_options() { return "print_suppressions=0"; }
}
