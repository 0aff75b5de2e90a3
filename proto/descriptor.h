/* descriptor.h: lugre.v1 as a serialized google.protobuf.FileDescriptorSet (protoc
 * --descriptor_set_out --include_imports at build time), for the schema of lugre.v1.Sample
 * that viewers (Foxglove WebSocket advertise) and MCAP recordings carry. */
#ifndef LUGRE_DESCRIPTOR_H
#define LUGRE_DESCRIPTOR_H

#include <stddef.h>

#define LUGRE_SAMPLE_SCHEMA "lugre.v1.Sample"

extern const unsigned char lugre_descriptor_set[];
extern const size_t lugre_descriptor_set_len;

#endif
