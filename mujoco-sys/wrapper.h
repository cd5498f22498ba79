#include <mujoco/mujoco.h>

/* Exported by libmujoco 2.2.2 but not declared in its public headers: the
   per-thread error and warning handlers used by MuJoCo's Python bindings. */
void _mjPRIVATE__set_tls_error_fn(void (*h)(const char*));
void (*_mjPRIVATE__get_tls_error_fn(void))(const char*);
void _mjPRIVATE__set_tls_warning_fn(void (*h)(const char*));
void (*_mjPRIVATE__get_tls_warning_fn(void))(const char*);
