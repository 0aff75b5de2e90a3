/* sample_msg.c: lugre_sample -> lugre.v1.Sample bytes with protobuf-c. */
#include "sample_msg.h"

#include <math.h>

#include "lugre/v1/lugre.pb-c.h"

size_t sample_msg_pack(const lugre_sample *s, const sample_ctx *c, uint8_t *out)
{
    Lugre__V1__Sample m = LUGRE__V1__SAMPLE__INIT;
    m.timestamp = s->t;
    m.session_id = c->session_id;
    m.seq = s->seq;
    m.config_version = c->config_version;
    m.x = s->x;
    m.v = s->v;
    m.z = s->z;
    m.l = s->l;
    m.friction = s->F;
    m.vp = s->vp;
    m.u = s->u;
    m.phase =
        fabs(s->v) < c->v_stick ? LUGRE__V1__PHASE__PHASE_STICK : LUGRE__V1__PHASE__PHASE_SLIP;
    return lugre__v1__sample__pack(&m, out);
}

double sample_v_stick(const lugre_session_detail *d)
{
    return lugre_stick_threshold(&d->model.p);
}
