/* Scene files: sw_scene_parse, what --scene reads. */
#include "fuzz_common.h"
#include "sw_scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size > 64 * 1024)
        return 0;
    char *text = fuzz_text(data, size);
    sw_scene sc;
    sw_error err = { { 0 }, 0 };
    if (sw_scene_parse("fuzz.scene", text, &sc, &err) == 0) {
        FUZZ_REQUIRE(sw_render_opts_check(&sc.render, &err) == 0, "scene: parsed into bad options: %s", err.msg);
        FUZZ_REQUIRE(sc.frames >= 1 && isfinite(sc.step), "scene: frames %d step %g", sc.frames, sc.step);
        FUZZ_REQUIRE(sc.render.image_w >= 1 && sc.render.image_h >= 1, "scene: image %dx%d", sc.render.image_w,
                     sc.render.image_h);
        FUZZ_REQUIRE(sc.render.nlights >= 0 && sc.render.nlights <= SW_MAX_LIGHTS, "scene: %d lights",
                     sc.render.nlights);
    } else {
        FUZZ_REQUIRE(err.msg[0], "scene: failed without a message");
    }
    free(text);
    return 0;
}
