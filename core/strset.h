/* strset.h — a set of borrowed strings with their first index, so that
 * duplicate checks (mapping keys, stimulus names, probe labels) take
 * linear time in the number of names instead of quadratic. */
#ifndef CARDEM_CORE_STRSET_H
#define CARDEM_CORE_STRSET_H

#include <stddef.h>

/** Open-addressing hash set; the strings are borrowed, not copied. */
typedef struct {
    const char **keys; /**< slot keys (NULL: empty) */
    size_t *index;     /**< index given when the key was added */
    size_t cap;        /**< slots, a power of two */
    size_t n;          /**< keys held */
} cdm_strset;

/** Add s with idx. Returns 0 when added, 1 when s was already there (its
 *  first index in *first, if not NULL), CARDEM_ENOMEM on allocation failure. */
int cdm_strset_add(cdm_strset *set, const char *s, size_t idx, size_t *first);
/** Index given when s was added, or -1 when s is not in the set. */
long long cdm_strset_find(const cdm_strset *set, const char *s);
/** Release the slots (the strings are not the set's). */
void cdm_strset_free(cdm_strset *set);

#endif
