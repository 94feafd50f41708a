/* Scene files: the shipped scenes, the parser's messages, --scene in the
 * shared options (later options override). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "sw_test.h"

#include "sw_opts.h"
#include "sw_scene.h"

static void ramp_eq(const sw_ramp *a, const sw_ramp *b)
{
    assert_int_equal(a->n, b->n);
    for (int i = 0; i < a->n; i++) {
        assert_int_equal(a->x[i], b->x[i]);
        assert_true(a->y[i] == b->y[i]);
    }
}

/* brain-volpack.scene spells out the defaults: loading it gives exactly
 * sw_render_opts_default, the VolPack example. */
static void test_volpack_scene_is_default(void **state)
{
    (void)state;
    sw_scene sc;
    sw_error err = { { 0 }, 0 };
    if (sw_scene_load("brain-volpack", &sc, &err) != 0)
        fail_msg("%s", err.msg);
    sw_render_opts d;
    sw_render_opts_default(&d);
    const sw_render_opts *o = &sc.render;
    ramp_eq(&o->scalar_ramp, &d.scalar_ramp);
    ramp_eq(&o->grad_ramp, &d.grad_ramp);
    for (int c = 0; c < 3; c++) {
        ramp_eq(&o->color_ramp[c], &d.color_ramp[c]);
        assert_true(o->ambient[c] == d.ambient[c] && o->diffuse[c] == d.diffuse[c] &&
                    o->specular_color[c] == d.specular_color[c]);
    }
    assert_true(o->min_voxel_opacity == d.min_voxel_opacity && o->max_ray_opacity == d.max_ray_opacity);
    assert_true(o->rgb == d.rgb && o->shading == d.shading && o->specular == d.specular &&
                o->depth_cue == d.depth_cue);
    assert_true(o->shininess == d.shininess && o->nlights == d.nlights);
    for (int a = 0; a < 3; a++)
        assert_true(o->lights[0].dir[a] == d.lights[0].dir[a] && o->lights[0].color[a] == d.lights[0].color[a]);
    assert_true(o->dc_front == d.dc_front && o->dc_density == d.dc_density);
    assert_int_equal(o->image_w, d.image_w);
    assert_int_equal(o->image_h, d.image_h);
    assert_string_equal(sc.dataset, "mri-brain-128");
    assert_string_equal(sc.view_spec, "130,-15");
    assert_string_equal(sc.name, "brain-volpack");
    assert_int_equal(sc.frames, 60);
}

static void test_shipped_scenes(void **state)
{
    (void)state;
    sw_scene sc;
    sw_error err = { { 0 }, 0 };
    if (sw_scene_load("brain-unshaded", &sc, &err) != 0)
        fail_msg("%s", err.msg);
    assert_int_equal(sc.render.shading, 0);
    assert_int_equal(sc.render.depth_cue, 0);
    if (sw_scene_load("phantom-rgb", &sc, &err) != 0)
        fail_msg("%s", err.msg);
    assert_int_equal(sc.render.rgb, 1);
    assert_int_equal(sc.render.nlights, 2);
    assert_true(sc.render.lights[1].dir[0] == -0.5 && sc.render.lights[1].color[2] == 0.6);
    assert_true(sc.render.color_ramp[2].y[2] == 0.95f);
    if (sw_scene_load("checker-hard", &sc, &err) != 0)
        fail_msg("%s", err.msg);
    assert_string_equal(sc.dataset, "checker-64");
    assert_true(sc.render.min_voxel_opacity == 0 && sc.render.max_ray_opacity == 1);
    assert_int_equal(sc.render.image_w, 128);
    assert_int_equal(sw_scene_load("no-such-scene", &sc, &err), -1);
    assert_non_null(strstr(err.msg, "no-such-scene"));
    assert_int_equal(err.usage, 1);
}

/* Each bad line gives FILE:LINE: SECTION.KEY: reason. */
static void test_parse_errors(void **state)
{
    (void)state;
    static const struct { const char *text, *want; } cases[] = {
        { "[dataset]\nname = x\n[shading]\nshininess = abc\n", "t.scene:4: shading.shininess: 'abc' is not a number" },
        { "[dataset]\nname = x\n\n# c\n[transfer]\nscalar_ramp = 0:0 30:1 20:1\n", "t.scene:6: transfer.scalar_ramp:" },
        { "[dataset]\nname = x\n[transfer]\nmax_ray_opacity = 2\n", "t.scene:4: transfer.max_ray_opacity: 2 is outside" },
        { "[dataset]\nname = x\n[view]\naxis = x\n", "t.scene:4: view.axis:" },
        { "[dataset]\nname = x\n[view]\nstart = sideways\n", "t.scene:4: view.start:" },
        { "[dataset]\nname = x\n[shading]\nglow = 1\n", "t.scene:4: shading.glow: unknown key" },
        { "[dataset]\nname = x\n[effects]\nfoo = 1\n", "t.scene:4: [effects]: unknown section" },
        { "name = x\n", "t.scene:1: name: key before any [section]" },
        { "[dataset]\nname x\n", "t.scene:2: 'name x': expected key = value" },
        { "[image]\nsize = 64\n", "t.scene: dataset.name: missing" },
        { "[dataset]\nname = x\n[image]\nsize = 0x5\n", "t.scene:4: image.size:" },
        { "[dataset]\nname = x\n[shading]\nlight = 1 2\n", "t.scene:4: shading.light: '1 2': expected 3 or 6 numbers" },
        { "[dataset]\nname = x\n[shading]\nambient = 1.5\n", "t.scene:4: shading.ambient:" },
        { "[dataset]\nname = x\n[depth_cue]\nenabled = maybe\n", "t.scene:4: depth_cue.enabled:" },
    };
    for (size_t i = 0; i < SW_ARRAY_LEN(cases); i++) {
        sw_scene sc;
        sw_error err = { { 0 }, 0 };
        assert_int_equal(sw_scene_parse("t.scene", cases[i].text, &sc, &err), -1);
        if (!strstr(err.msg, cases[i].want))
            fail_msg("case %zu: got '%s', want '%s'", i, err.msg, cases[i].want);
    }
    /* comments, blanks, CRLF, several lights replacing the default */
    sw_scene sc;
    sw_error err = { { 0 }, 0 };
    const char *ok = "; comment\r\n[dataset]\r\n  name =  phantom-ct-64  \r\n[shading]\nlight = 0 0 1\nlight = 1 0 0 0.5 0.5 0.5\n"
                     "specular = off\n[color]\nmode = rgb\n[view]\nstart = +x\nframes = 5\nstep = -2.5\n";
    if (sw_scene_parse("ok.scene", ok, &sc, &err) != 0)
        fail_msg("%s", err.msg);
    assert_string_equal(sc.dataset, "phantom-ct-64");
    assert_int_equal(sc.render.nlights, 2);
    assert_true(sc.render.lights[1].color[0] == 0.5);
    assert_int_equal(sc.render.specular, 0);
    assert_int_equal(sc.render.rgb, 1);
    assert_int_equal(sc.frames, 5);
    assert_true(sc.step == -2.5);
}

/* --scene fills the options; options after it win, options before it are
 * replaced by the scene. */
static void test_opts_scene(void **state)
{
    (void)state;
    char dir[] = "/tmp/sw-scene-XXXXXX";
    assert_non_null(mkdtemp(dir));
    char path[128];
    snprintf(path, sizeof path, "%s/my.scene", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fputs("[dataset]\nname = noise-16\n[image]\nsize = 48x32\n[view]\nstart = 10,20\nframes = 7\nstep = 4\n"
          "[shading]\nmodel = none\n", f);
    fclose(f);
    sw_opts o;
    sw_error err = { { 0 }, 0 };
    sw_opts_default(&o);
    char *argv[] = { "render", "--size", "100", "--scene", path, "--frames", "3", NULL };
    if (sw_opts_parse(&o, SW_OPT_RENDER, 7, argv, NULL, &err) != 0)
        fail_msg("%s", err.msg);
    assert_string_equal(o.dataset, "noise-16");
    assert_int_equal(o.render.image_w, 48);   /* the scene replaced --size 100 */
    assert_int_equal(o.render.image_h, 32);
    assert_int_equal(o.frames, 3);            /* --frames after it overrides */
    assert_true(o.step == 4);
    assert_int_equal(o.render.shading, 0);
    assert_string_equal(o.view_spec, "10,20");
    assert_string_equal(o.scene, path);
    sw_opts_default(&o);
    char *bad[] = { "render", "--scene", "/nonexistent/x.scene", NULL };
    assert_int_equal(sw_opts_parse(&o, SW_OPT_RENDER, 3, bad, NULL, &err), -1);
    assert_int_equal(err.usage, 1);
    unlink(path);
    assert_int_equal(rmdir(dir), 0);
}

static const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_volpack_scene_is_default),
    cmocka_unit_test(test_shipped_scenes),
    cmocka_unit_test(test_parse_errors),
    cmocka_unit_test(test_opts_scene),
};

SW_TEST_MAIN("scene", tests)
