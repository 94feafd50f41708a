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

/* The bounded reader (sw_load.c). The data of a raw volume: opens `path`
 * (plain or gzip), skips `at` bytes and `lines` lines (NRRD line skip),
 * then `skip` bytes (-1: the data ends the file, which must then be plain
 * and regular; `field` names the header field that set it), then reads
 * exactly `need` bytes into *out (caller frees); trailing data is an
 * error. `what` names the data in messages. `gz_field`: NULL, or the header
 * field that says the file is gzip, as messages name it (then a plain file
 * is an error). */
int sw_ds_read_raw(const char *path, const char *gz_field, uint64_t at, long long skip,
                   const char *field, long long lines, size_t need, const char *what,
                   unsigned char **out, sw_error *err);
/* A text header (.mhd, .nhdr): at most SW_DS_HEADER_CAP bytes,
 * NUL-terminated; *complete says whether that was the whole file. */
#define SW_DS_HEADER_CAP ((size_t)1 << 20)
int sw_ds_read_head(const char *path, unsigned char **buf, size_t *len, int *complete, sw_error *err);
/* Name, source ("path", or "path (data: data)") and checksum of a volume
 * read from a file. */
void sw_ds_finish_file_volume(sw_volume *v, const char *path, const char *data);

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
