/* The test host's fmi2CallbackLogger. It formats exactly as FMPy's logger
 * proxy does (vsnprintf of the message as a printf format), so an FMU that
 * passed user text as the format would corrupt memory or crash here, and
 * hands the result to Rust together with the componentEnvironment. */
#include <stdarg.h>
#include <stdio.h>

typedef void *fmi2ComponentEnvironment;
typedef const char *fmi2String;

void fmi2_testkit_record(fmi2ComponentEnvironment env, fmi2String instance_name, int status,
                         fmi2String category, const char *text);

void fmi2_testkit_logger(fmi2ComponentEnvironment env, fmi2String instance_name, int status,
                         fmi2String category, fmi2String message, ...) {
    char buffer[8192];
    va_list args;
    va_start(args, message);
    int n = vsnprintf(buffer, sizeof buffer, message, args);
    va_end(args);
    if (n < 0) {
        buffer[0] = '\0';
    }
    fmi2_testkit_record(env, instance_name, status, category, buffer);
}
