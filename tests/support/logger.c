/* A printf-style FMI 2.0 logger for the C-API tests: formats the message as
 * a real master does (the FMI message is a printf format) and hands it to
 * Rust, with the componentEnvironment it was given. */
#include <stdarg.h>
#include <stdio.h>

extern void test_log_record(void *env, const char *instance, int status,
                            const char *category, const char *message);

void test_logger(void *env, const char *instance, int status,
                 const char *category, const char *message, ...) {
  char buffer[8192];
  va_list args;
  va_start(args, message);
  vsnprintf(buffer, sizeof buffer, message, args);
  va_end(args);
  test_log_record(env, instance, status, category, buffer);
}
