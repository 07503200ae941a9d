/* xml_scan.h — a small XML tag scanner for the files siloflow writes (.vti, .vtp,
 * .pvd); internal. It reports tags one by one with their attributes; the caller keeps
 * the nesting stack. It knows start/end/empty tags, attributes in ' or " quotes with
 * the five predefined entities, declarations <?...?>, comments and <!...>. */
#ifndef SF_IO_XML_SCAN_H
#define SF_IO_XML_SCAN_H

#include <stdbool.h>
#include <stddef.h>

#define SF_XML_MAX_ATTRS 24

typedef enum { SF_XML_OPEN, SF_XML_CLOSE, SF_XML_EMPTY } sf_xml_tag_kind;

typedef struct sf_xml_attr {
  const char *name, *value; /* not NUL-terminated; value still entity-encoded */
  size_t name_len, value_len;
} sf_xml_attr;

typedef struct sf_xml_tag {
  sf_xml_tag_kind kind;
  const char *name;
  size_t name_len;
  int nattrs;
  sf_xml_attr attrs[SF_XML_MAX_ATTRS];
  size_t start, end; /* offset of '<' and just after '>' */
} sf_xml_tag;

/* Finds the next tag at or after *pos; on success *pos = tag->end. Returns 1 for a tag,
 * 0 when only text remains, -1 for malformed markup (*pos then points at it). */
int sf_xml_next(const char *buf, size_t len, size_t *pos, sf_xml_tag *tag);
/* True if the tag's name is name. */
bool sf_xml_is(const sf_xml_tag *tag, const char *name);
/* Copies attribute name's decoded value into out (size bytes); false if missing,
 * too long or with an unknown entity. */
bool sf_xml_attr_get(const sf_xml_tag *tag, const char *name, char *out, size_t size);

#endif
