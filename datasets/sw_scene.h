/*
 * sw_scene — scenes as data files (datasets/scenes/NAME.scene): what to render
 * and how it looks, in one place that render, run, matrix and accuracy
 * accept through --scene.
 *
 * Format: INI, read by sw_ini (kernels/base/sw_ini.h): '#' or ';' at the
 * start of a line (after blanks) is a comment, ';' after a blank starts an
 * inline comment; "[section]" opens a section; "key = value" sets a key.
 * Every key a scene leaves out keeps its default, which is VolPack's example
 * scene (sw_render_opts_default; view 130,-15, 3 degrees a frame, 1 frame).
 *
 *   [scene]     description = one line
 *   [dataset]   name = catalog name or volume path            (required)
 *   [transfer]  scalar_ramp = X:Y X:Y ...   (X 0..255, Y opacity 0..1)
 *               gradient_ramp = X:Y ...     (X 0..221, VolPack's units)
 *               min_voxel_opacity = A       max_ray_opacity = A
 *   [color]     mode = grey | rgb
 *               ramp = X:Y ...  (grey, or all three channels)
 *               red = ..., green = ..., blue = ...   (unshaded colour over scalar)
 *   [shading]   model = phong | none
 *               ambient = R [G B]   diffuse = R [G B]
 *               specular = off | R [G B]   shininess = N
 *               light = DX DY DZ [R G B]   (direction towards the light, VolPack's
 *                       eye convention; repeat for up to 4 lights; the first
 *                       `light` of a file replaces the default light)
 *   [depth_cue] enabled = yes | no   front = F   density = D
 *   [view]      start = Y,X | +x,-x,+y,-y,+z,-z   axis = y   step = DEG   frames = N
 *   [image]     size = N | WxH
 *
 * The view path rotates about the vertical axis (sw_view_for_frame), so
 * `axis` accepts y only and says so for anything else.
 *
 * Errors name FILE:LINE: SECTION.KEY and the reason; checks that need the
 * whole file (sw_render_opts_check) name FILE and the field.
 */
#ifndef SW_SCENE_H
#define SW_SCENE_H

#include <stddef.h>

#include "sw_classify.h"
#include "sw_util.h"
#include "sw_view.h"

typedef struct sw_scene {
    char path[1024];             /* the file it was read from */
    char name[128];              /* file base name without ".scene" */
    char description[256];
    char dataset[1024];
    sw_render_opts render;
    char view_spec[64];
    sw_view view;
    double step;                 /* degrees per frame about the vertical axis */
    int frames;
} sw_scene;

/* Resolves `spec` to a scene file: a path (contains '/' or ends in
 * ".scene") is used as it is; a bare NAME is looked up as NAME.scene in
 * $SHEARBENCH_SCENES, ./datasets/scenes, and datasets/scenes next to the
 * running binary's parent folders. -1 with err listing where it looked. */
int sw_scene_find(const char *spec, char *path, size_t n, sw_error *err);

/* Parses scene text; `path` names the file in messages. */
int sw_scene_parse(const char *path, const char *text, sw_scene *out, sw_error *err);

/* sw_scene_find + read + sw_scene_parse. */
int sw_scene_load(const char *spec, sw_scene *out, sw_error *err);

#endif
