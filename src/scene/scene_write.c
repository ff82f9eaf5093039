/* scene_write.c: a scene in memory back to `.scene` text (scene.h scene_format, scene_write), in
 * the grammar scene.c reads (docs/scene-format.md), so a program that changes a scene (the bench
 * scales its rigs) edits the struct and never tokenises a scene file itself. */
#include "scene/scene.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fsutil.h"

/* Doubles as %.17g and floats as %.9g read back to the same value. */
#define SW_D "%.17g"
#define SW_F "%.9g"

/* A name or file written as one token: not empty, no blank, no '#' (lex.h's rules). */
static int sw_token_ok(const char *t)
{
    return t[0] && !strpbrk(t, " \t\r\n#");
}

static int sw_check(const scene *s, const char *what, const char *t, ldir_err *e)
{
    if (sw_token_ok(t)) return 0;
    return err_set(e, LDIR_ERANGE, s->path, 0, "%s '%s' is empty or has a blank or '#': a scene file cannot hold it",
                   what, t);
}

static void sw_v3(FILE *f, const char *kw, v3 v)
{
    fprintf(f, " %s " SW_D " " SW_D " " SW_D, kw, v.x, v.y, v.z);
}

static void sw_rgb(FILE *f, const float c[3])
{
    fprintf(f, " " SW_F " " SW_F " " SW_F, (double)c[0], (double)c[1], (double)c[2]);
}

static int sw_material(FILE *f, const scene *s, const scene_material *m, ldir_err *e)
{
    if (sw_check(s, "material name", m->name, e)) return e->code;
    fprintf(f, "material %s color", m->name);
    sw_rgb(f, m->color);
    switch (m->tex) {
    case TEX_CHECKER:
    case TEX_STRIPES:
        fprintf(f, " texture %s " SW_D, m->tex == TEX_CHECKER ? "checker" : "stripes", m->tex_size);
        sw_rgb(f, m->tex_color);
        break;
    case TEX_NOISE: fprintf(f, " texture noise " SW_D, m->tex_size); break;
    case TEX_IMAGE:
        if (sw_check(s, "texture image file", m->tex_file, e)) return e->code;
        fprintf(f, " texture image %s", m->tex_file);
        break;
    default: break;
    }
    fputc('\n', f);
    return 0;
}

static int sw_prim(FILE *f, const scene *s, const scene_prim *p, ldir_err *e)
{
    const char *mat = p->material >= 0 ? s->materials[p->material].name : NULL;
    switch (p->kind) {
    case PRIM_SPHERE:
        sw_v3(f, "sphere center", p->a);
        fprintf(f, " radius " SW_D, p->radius);
        break;
    case PRIM_ELLIPSOID:
        sw_v3(f, "ellipsoid center", p->a);
        sw_v3(f, "radii", p->radii);
        break;
    case PRIM_CAPSULE:
    case PRIM_CYLINDER:
        sw_v3(f, p->kind == PRIM_CAPSULE ? "capsule from" : "cylinder from", p->a);
        sw_v3(f, "to", p->b);
        fprintf(f, " radius " SW_D, p->radius);
        break;
    case PRIM_BOX:
        sw_v3(f, "box min", p->a);
        sw_v3(f, "max", p->b);
        break;
    case PRIM_MESH:
        if (sw_check(s, "mesh file", p->file, e)) return e->code;
        fprintf(f, "mesh %s", p->file);
        if (p->fit > 0) fprintf(f, " fit " SW_D, p->fit);
        if (p->has_at) sw_v3(f, "at", p->at);
        sw_v3(f, "rotate", p->rotate_deg);
        fprintf(f, " scale " SW_D, p->scale);
        break;
    default: LDIR_ASSERT(0);
    }
    /* analytic primitives always name a material (scene.c); a mesh may keep its own */
    if (mat) fprintf(f, " material %s", mat);
    fputc('\n', f);
    return 0;
}

static void sw_rest(FILE *f, const scene *s)
{
    for (int i = 0; i < s->nrigs; i++) {
        const scene_rig *r = &s->rigs[i];
        fprintf(f, "rig circle radius " SW_D " height " SW_D " fov " SW_D " res %d %d dense %d sparse_every %d\n",
                r->radius, r->height, r->fov, r->w, r->h, r->dense, r->sparse_every);
    }
    if (s->walk.set) {
        fprintf(f, "walk inner " SW_D " outer " SW_D, s->walk.inner, s->walk.outer);
        if (s->walk.has_y) fprintf(f, " ymin " SW_D " ymax " SW_D, s->walk.ymin, s->walk.ymax);
        fputc('\n', f);
    }
    const char *const fx_name[4] = {"depth_noise", "turntable_jitter", "lift_jitter", "grazing_dropout"};
    const double fx[4] = {s->fx.depth_noise, s->fx.turntable_jitter, s->fx.lift_jitter, s->fx.grazing_dropout};
    for (int k = 0; k < 4; k++)
        if (fx[k] != 0) fprintf(f, "effect %s " SW_D "\n", fx_name[k], fx[k]);
}

int scene_format(const scene *s, char **text, size_t *len, ldir_err *e)
{
    *text = NULL;
    *len = 0;
    if (sw_check(s, "scene name", s->name, e)) return e->code;
    char *buf = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&buf, &n);
    if (!f) return err_set(e, LDIR_ENOMEM, s->path, 0, "out of memory writing the scene");
    int rc = 0;
    fprintf(f, "name %s\n", s->name);
    if (s->has_light) fprintf(f, "light " SW_D " " SW_D " " SW_D "\n", s->light_given.x, s->light_given.y, s->light_given.z);
    fprintf(f, "ambient " SW_D "\nseed %lu\n", s->ambient, s->seed);
    for (int i = 0; i < s->nmaterials && !rc; i++) rc = sw_material(f, s, &s->materials[i], e);
    for (int i = 0; i < s->nprims && !rc; i++) rc = sw_prim(f, s, &s->prims[i], e);
    if (!rc) sw_rest(f, s);
    const int bad = ferror(f);
    fclose(f);
    if (!rc && bad) rc = err_set(e, LDIR_ENOMEM, s->path, 0, "out of memory writing the scene");
    if (rc) {
        free(buf);
        return rc;
    }
    *text = buf;
    *len = n;
    return 0;
}

int scene_write(const scene *s, const char *path, ldir_err *e)
{
    char *text;
    size_t len;
    int rc = scene_format(s, &text, &len, e);
    if (!rc) rc = fs_mkdirs_for(path, e);
    if (!rc) rc = fs_write_atomic(path, text, len, e);
    free(text);
    return rc;
}
