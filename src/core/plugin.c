/* plugin.c: finding and loading ldir's plugins (plugin.h). */
#include "core/plugin.h"

#include <dlfcn.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

void *plugin_open(const char *file, char *why, size_t nwhy)
{
    char dir[PATH_MAX], path[PATH_MAX + 64];
    const char *env = getenv("LDIR_LIBDIR");
    if (env && *env) {
        snprintf(dir, sizeof dir, "%s", env);
    } else {
        ssize_t n = readlink("/proc/self/exe", dir, sizeof dir - 1);
        if (n <= 0) {
            snprintf(why, nwhy, "cannot find the executable's folder (/proc/self/exe)");
            return NULL;
        }
        dir[n] = 0;
        char *slash = strrchr(dir, '/');
        if (slash) *slash = 0;
    }
    snprintf(path, sizeof path, "%s/%s", dir, file);
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) snprintf(why, nwhy, "%s", dlerror());
    return h;
}

int plugin_sym(void *h, const char *file, const char *name, void *fn, char *why, size_t nwhy)
{
    void *p = dlsym(h, name);
    if (!p) {
        snprintf(why, nwhy, "%s: no %s", file, name);
        return -1;
    }
    memcpy(fn, &p, sizeof p); /* POSIX: a data pointer from dlsym converts to a function pointer */
    return 0;
}
