/* The logger callback the testbed hands every FMU it instantiates.
 *
 * FMI 2.0's logger is variadic (the message is a printf format), which
 * stable Rust cannot define, so this formats the message and hands it to
 * testbed_fmi2_log (cosim/src/unit/fmi2_slave.rs). Unlike the `fmi` crate's
 * logger it takes NULL for any string: PythonFMU logs with a NULL category,
 * and a master must not crash on an FMU's error report. */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

void testbed_fmi2_log(void *environment, const char *instance, int status, const char *category,
                      const char *message);

void testbed_fmi2_logger(void *environment, const char *instance, int status, const char *category,
                         const char *message, ...) {
    if (message == NULL) {
        testbed_fmi2_log(environment, instance, status, category, "");
        return;
    }
    char line[1024];
    va_list args;
    va_start(args, message);
    int n = vsnprintf(line, sizeof line, message, args);
    va_end(args);
    if (n < 0) {
        /* Not a format this C library understands: the text as given. */
        testbed_fmi2_log(environment, instance, status, category, message);
        return;
    }
    if ((size_t)n < sizeof line) {
        testbed_fmi2_log(environment, instance, status, category, line);
        return;
    }
    char *long_line = malloc((size_t)n + 1);
    if (long_line == NULL) {
        testbed_fmi2_log(environment, instance, status, category, line);
        return;
    }
    va_start(args, message);
    vsnprintf(long_line, (size_t)n + 1, message, args);
    va_end(args);
    testbed_fmi2_log(environment, instance, status, category, long_line);
    free(long_line);
}
