/* strset.c — open addressing with linear probing, FNV-1a hashes, grown at
 * half load (Knuth, TAOCP vol. 3, section 6.4, algorithm L). */
#include "strset.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "cardem/module.h"

static uint64_t fnv1a(const char *s)
{
    uint64_t h = 14695981039346656037ull; /* FNV-1a 64-bit offset basis and prime (Fowler, Noll, Vo) */
    for (; *s; s++)
        h = (h ^ (unsigned char)*s) * 1099511628211ull;
    return h;
}

static size_t slot_of(const cdm_strset *set, const char *s)
{
    size_t mask = set->cap - 1, i = (size_t)fnv1a(s) & mask;
    while (set->keys[i] && strcmp(set->keys[i], s) != 0)
        i = (i + 1) & mask;
    return i;
}

static int grow(cdm_strset *set)
{
    size_t cap = set->cap ? set->cap * 2 : 64;
    cdm_strset next = {calloc(cap, sizeof *next.keys), malloc(cap * sizeof *next.index), cap, 0};
    if (!next.keys || !next.index) {
        free(next.keys);
        free(next.index);
        return CARDEM_ENOMEM;
    }
    for (size_t i = 0; i < set->cap; i++)
        if (set->keys[i]) {
            size_t j = slot_of(&next, set->keys[i]);
            next.keys[j] = set->keys[i];
            next.index[j] = set->index[i];
            next.n++;
        }
    cdm_strset_free(set);
    *set = next;
    return 0;
}

int cdm_strset_add(cdm_strset *set, const char *s, size_t idx, size_t *first)
{
    if (2 * (set->n + 1) > set->cap) {
        int rc = grow(set);
        if (rc)
            return rc;
    }
    size_t i = slot_of(set, s);
    if (set->keys[i]) {
        if (first)
            *first = set->index[i];
        return 1;
    }
    set->keys[i] = s;
    set->index[i] = idx;
    set->n++;
    return 0;
}

long long cdm_strset_find(const cdm_strset *set, const char *s)
{
    if (set->cap == 0)
        return -1;
    size_t i = slot_of(set, s);
    return set->keys[i] ? (long long)set->index[i] : -1;
}

void cdm_strset_free(cdm_strset *set)
{
    free(set->keys);
    free(set->index);
    set->keys = NULL;
    set->index = NULL;
    set->cap = set->n = 0;
}
