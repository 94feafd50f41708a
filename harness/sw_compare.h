/*
 * sw_compare — VolPack (libvolpack1-dev, linked in) as a renderer other
 * commands can call: set up exactly as `shearbench compare volpack` does
 * (VolPack's rendervolume example with our transfer function, shading and
 * depth cueing; grey scenes with one light only).
 */
#ifndef SW_COMPARE_H
#define SW_COMPARE_H

#include "sw_classify.h"
#include "sw_image.h"
#include "sw_view.h"
#include "sw_volume.h"

typedef struct sw_compare_vp sw_compare_vp;

/* Classifies `vol` with VolPack; NULL with err on failure. */
sw_compare_vp *sw_compare_vp_new(const sw_volume *vol, const sw_render_opts *ro, sw_error *err);
/* Renders `view`; when img is non-NULL (image_w x image_h, allocated by the
 * caller) stores VolPack's 8-bit luminance there as grey, alpha 1. */
int  sw_compare_vp_render(sw_compare_vp *vp, const sw_view *view, sw_image *img, sw_error *err);
void sw_compare_vp_free(sw_compare_vp *vp);

#endif
