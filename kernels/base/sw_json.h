/*
 * sw_json — reading fields of a JSON object (jansson) where a missing or
 * mistyped field has a value that says so: the readers of records, tuning
 * curves and accuracy files take a number or a string this way and check
 * it where it matters (a record's fields are type-checked first).
 */
#ifndef SW_JSON_H
#define SW_JSON_H

#include <jansson.h>

/* o[k] when it is a number, else NAN (also when o is NULL). */
double sw_json_num(json_t *o, const char *k);
/* o[k] when it is a string, else "" (also when o is NULL). */
const char *sw_json_str(json_t *o, const char *k);

#endif
