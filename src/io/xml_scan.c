/* xml_scan.c — tag-level XML scanning (see xml_scan.h); enough to read back the VTK
 * XML and .pvd files of vtk.c and to check that their markup is well formed. */
#include "io/xml_scan.h"

#include <string.h>

static bool is_space(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

static bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == ':' || c == '.' || c == '-';
}

/* Index of the first occurrence of needle at or after from, or len. */
static size_t find(const char *buf, size_t len, size_t from, const char *needle) {
  size_t n = strlen(needle);
  for (size_t i = from; i + n <= len; i++)
    if (memcmp(buf + i, needle, n) == 0) return i;
  return len;
}

int sf_xml_next(const char *buf, size_t len, size_t *pos, sf_xml_tag *tag) {
  size_t i = *pos;
  for (;;) {
    while (i < len && buf[i] != '<') i++;
    if (i >= len) {
      *pos = len;
      return 0;
    }
    if (i + 1 < len && buf[i + 1] == '?') {
      size_t e = find(buf, len, i + 2, "?>");
      if (e >= len) break;
      i = e + 2;
      continue;
    }
    if (i + 3 < len && memcmp(buf + i, "<!--", 4) == 0) {
      size_t e = find(buf, len, i + 4, "-->");
      if (e >= len) break;
      i = e + 3;
      continue;
    }
    if (i + 1 < len && buf[i + 1] == '!') {
      size_t e = find(buf, len, i + 2, ">");
      if (e >= len) break;
      i = e + 1;
      continue;
    }
    tag->start = i;
    tag->nattrs = 0;
    size_t j = i + 1;
    tag->kind = SF_XML_OPEN;
    if (j < len && buf[j] == '/') {
      tag->kind = SF_XML_CLOSE;
      j++;
    }
    tag->name = buf + j;
    while (j < len && is_name_char(buf[j])) j++;
    tag->name_len = (size_t)(buf + j - tag->name);
    if (tag->name_len == 0) break;
    for (;;) {
      while (j < len && is_space(buf[j])) j++;
      if (j >= len) goto malformed;
      if (buf[j] == '>') {
        tag->end = j + 1;
        *pos = tag->end;
        return 1;
      }
      if (buf[j] == '/' && tag->kind == SF_XML_OPEN && j + 1 < len && buf[j + 1] == '>') {
        tag->kind = SF_XML_EMPTY;
        tag->end = j + 2;
        *pos = tag->end;
        return 1;
      }
      if (tag->kind == SF_XML_CLOSE || tag->nattrs == SF_XML_MAX_ATTRS) goto malformed;
      sf_xml_attr *a = &tag->attrs[tag->nattrs];
      a->name = buf + j;
      while (j < len && is_name_char(buf[j])) j++;
      a->name_len = (size_t)(buf + j - a->name);
      if (a->name_len == 0) goto malformed;
      while (j < len && is_space(buf[j])) j++;
      if (j >= len || buf[j] != '=') goto malformed;
      j++;
      while (j < len && is_space(buf[j])) j++;
      if (j >= len || (buf[j] != '"' && buf[j] != '\'')) goto malformed;
      char quote = buf[j++];
      a->value = buf + j;
      while (j < len && buf[j] != quote && buf[j] != '<') j++;
      if (j >= len || buf[j] != quote) goto malformed;
      a->value_len = (size_t)(buf + j - a->value);
      j++;
      /* Attributes must be separated by white space. */
      if (j < len && !is_space(buf[j]) && buf[j] != '>' && buf[j] != '/') goto malformed;
      for (int k = 0; k < tag->nattrs; k++)
        if (tag->attrs[k].name_len == a->name_len &&
            memcmp(tag->attrs[k].name, a->name, a->name_len) == 0)
          goto malformed;
      tag->nattrs++;
    }
  }
malformed:
  *pos = i;
  return -1;
}

bool sf_xml_is(const sf_xml_tag *tag, const char *name) {
  return tag->name_len == strlen(name) && memcmp(tag->name, name, tag->name_len) == 0;
}

bool sf_xml_attr_get(const sf_xml_tag *tag, const char *name, char *out, size_t size) {
  size_t name_len = strlen(name);
  for (int k = 0; k < tag->nattrs; k++) {
    const sf_xml_attr *a = &tag->attrs[k];
    if (a->name_len != name_len || memcmp(a->name, name, name_len) != 0) continue;
    static const struct {
      const char *entity;
      char c;
    } entities[] = {
        {"&amp;", '&'}, {"&lt;", '<'}, {"&gt;", '>'}, {"&quot;", '"'}, {"&apos;", '\''}};
    size_t n = 0;
    for (size_t i = 0; i < a->value_len;) {
      if (n + 1 >= size) return false;
      if (a->value[i] != '&') {
        out[n++] = a->value[i++];
        continue;
      }
      bool known = false;
      for (size_t e = 0; e < sizeof entities / sizeof entities[0]; e++) {
        size_t el = strlen(entities[e].entity);
        if (i + el <= a->value_len && memcmp(a->value + i, entities[e].entity, el) == 0) {
          out[n++] = entities[e].c;
          i += el;
          known = true;
          break;
        }
      }
      if (!known) return false;
    }
    out[n] = '\0';
    return true;
  }
  return false;
}
