/* Internal to datasets/: helpers shared by the loaders, the stack reader
 * and the catalog. Not part of the public API. */
#ifndef SW_DATASET_INT_H
#define SW_DATASET_INT_H

#include <stddef.h>
#include <stdint.h>

#include "sw_volume.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Element types found in files, before conversion to an sw_voxel_type. */
typedef enum sw_raw_type {
    SW_RAW_U8, SW_RAW_I8, SW_RAW_U16, SW_RAW_I16,
    SW_RAW_U32, SW_RAW_I32, SW_RAW_F32, SW_RAW_F64,
} sw_raw_type;

size_t sw_raw_size(sw_raw_type t);

/* Converts n = dim product elements of `t` (big_endian: file byte order)
 * at src into a new volume following the rules in sw_dataset.h, checks
 * float data for NaN/Inf, sets range. `what` names the file in messages. */
int sw_ds_raw_to_volume(const void *src, sw_raw_type t, int big_endian, const int dim[3],
                        const char *what, sw_volume *out, sw_error *err);

/* Base name of a path, without directories and the given extensions. */
void sw_ds_base_name(const char *path, char *out, size_t n);

/* OpenImageIO shim (sw_stack_oiio.cc). bits: 8, 16, or 32 (float). */
int sw_stack_oiio_info(const char *path, int *width, int *height, int *bits, sw_error *err);
/* Reads one channel (see sw_load_stack) into dst, width*height values of
 * 1, 2 or 4 bytes per `bits`. */
int sw_stack_oiio_read(const char *path, int width, int height, int bits, void *dst, sw_error *err);
int sw_stack_oiio_write(const char *path, int width, int height, int bits, const void *src,
                       sw_error *err);

#ifdef __cplusplus
}
#endif

#endif
