/* plugin.h: shared libraries ldir loads on first use (the image library, image/img_load.c; the GL
 * scanner and mesh renderer, capture/gl_load.c). A plugin is looked for in $LDIR_LIBDIR if set,
 * else in the executable's own folder (/proc/self/exe). The executable exports its symbols
 * (-rdynamic) for the plugin's calls back into ldir; a plugin binds its internal calls to itself
 * (-Bsymbolic-functions), so a forwarder of the same name in the executable never sees them.
 *
 *     char why[PLUGIN_WHY_BYTES];
 *     void *h = plugin_open("ldir-gl.so", why, sizeof why);      // NULL: why says so
 *     int (*f)(int);
 *     if (!h || plugin_sym(h, "ldir-gl.so", "name", &f, why, sizeof why)) ... why ...
 */
#ifndef LDIR_CORE_PLUGIN_H
#define LDIR_CORE_PLUGIN_H

#include <stddef.h>

#define PLUGIN_WHY_BYTES 4608

/* dlopen(RTLD_NOW | RTLD_LOCAL) of file in the plugin folder; NULL with the reason in why. */
void *plugin_open(const char *file, char *why, size_t nwhy);
/* *fn = the function `name` of plugin h (fn: the address of a function pointer); 0, or -1 with
 * "FILE: no NAME" in why. */
int plugin_sym(void *h, const char *file, const char *name, void *fn, char *why, size_t nwhy);

#endif
