/* gen_corpus.c: writes the seed corpus of the fuzz targets into DIR/<target>/ (the committed
 * fuzz/corpus/ was made by `gen_corpus fuzz/corpus`; scripts/fuzz.sh --regen runs it again):
 *   fuzz_request       valid requests, framed as the target reads them (2-byte length, bytes),
 *                      one per file, and a few sequences (step, snapshot, restore, get; a
 *                      BatchStep and its retry)
 *   fuzz_snapshot      Snapshot blobs of the fuzz service's sessions (first byte 0: as is)
 *   fuzz_session_file  session files of the same sessions, and of one made by a client with
 *                      a client_id (format 3, its Create's retry entry) (first byte 0: as is)
 * Everything comes from a live service (fuzz_common.c), so the seeds are what the daemon
 * really reads. */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "checkpoint.h"
#include "codec.h"
#include "fuzz_common.h"
#include "snapshot.h"

static const char *s_dir;

static void s_file(const char *target, const char *name, const uint8_t *a, size_t alen,
                   const uint8_t *b, size_t blen)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/%s", s_dir, target);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/%s/%s", s_dir, target, name);
    FILE *f = fopen(path, "wb");
    if (!f || fwrite(a, 1, alen, f) != alen || (blen && fwrite(b, 1, blen, f) != blen)) {
        fprintf(stderr, "gen_corpus: %s: %s\n", path, strerror(errno));
        exit(1);
    }
    fclose(f);
}

/* Appends one framed request to buf. */
static size_t s_frame(uint8_t *buf, size_t at, Lugre__V1__Request *q, uint64_t id)
{
    q->request_id = id;
    size_t n = lugre__v1__request__get_packed_size(q);
    buf[at] = (uint8_t)(n & 0xff);
    buf[at + 1] = (uint8_t)(n >> 8);
    lugre__v1__request__pack(q, buf + at + 2);
    return at + 2 + n;
}

static void s_req(const char *name, Lugre__V1__Request *q)
{
    static uint8_t buf[1 << 16];
    size_t n = s_frame(buf, 0, q, 100);
    s_file("fuzz_request", name, buf, n, NULL, 0);
}

/* The requests the seeds are made of; the sequences reuse their bodies, changed as they go. */
typedef struct s_gen {
    lugri_service *svc;
    Lugre__V1__Request q;
    Lugre__V1__Hello h;
    Lugre__V1__List ls;
    Lugre__V1__Stats sts;
    Lugre__V1__Create c, c2;
    Lugre__V1__StreamSettings ss;
    Lugre__V1__SolverSettings so;
    Lugre__V1__Param p, *pp[1];
    Lugre__V1__SessionRef ref;
    Lugre__V1__Step st, bs[3], *bsp[3];
    Lugre__V1__Inputs in;
    Lugre__V1__Configure cf;
    Lugre__V1__SetInputs si;
    Lugre__V1__Run run;
    Lugre__V1__ReadTrace rt;
    Lugre__V1__Linearize li;
    Lugre__V1__BatchStep bst;
    Lugre__V1__Restore rs;
    uint8_t *snap_bytes; /* the Snapshot reply of session 1, packed and unpacked */
    size_t snap_len;
    Lugre__V1__Reply *snap;
} s_gen;

/* One valid request of each kind on no session or a session's life, a file each. */
static void s_singles_sessions(s_gen *g)
{
    Lugre__V1__Request *q = &g->q;
    *q = (Lugre__V1__Request)LUGRE__V1__REQUEST__INIT;
    g->h = (Lugre__V1__Hello)LUGRE__V1__HELLO__INIT;
    g->h.major = 1, g->h.client = (char *)"gen_corpus";
    q->body_case = LUGRE__V1__REQUEST__BODY_HELLO, q->hello = &g->h;
    s_req("hello", q);
    g->ls = (Lugre__V1__List)LUGRE__V1__LIST__INIT;
    q->body_case = LUGRE__V1__REQUEST__BODY_LIST, q->list = &g->ls;
    s_req("list", q);
    g->sts = (Lugre__V1__Stats)LUGRE__V1__STATS__INIT;
    q->body_case = LUGRE__V1__REQUEST__BODY_STATS, q->stats = &g->sts;
    s_req("stats", q);
    g->c = (Lugre__V1__Create)LUGRE__V1__CREATE__INIT;
    g->ss = (Lugre__V1__StreamSettings)LUGRE__V1__STREAM_SETTINGS__INIT;
    g->so = (Lugre__V1__SolverSettings)LUGRE__V1__SOLVER_SETTINGS__INIT;
    g->p = (Lugre__V1__Param)LUGRE__V1__PARAM__INIT;
    g->pp[0] = &g->p;
    g->p.name = (char *)"sigma0", g->p.value = 1000;
    g->ss.enabled = 1, g->ss.batch_samples = 8, g->ss.decimation = 2;
    g->so.method = LUGRE__V1__METHOD__RK4, g->so.dt = 0.005;
    g->c.preset = (char *)"paper-sigma2-0.2", g->c.label = (char *)"seed", g->c.n_params = 1;
    g->c.params = g->pp, g->c.stream = &g->ss, g->c.solver = &g->so, g->c.ring_capacity = 64;
    q->body_case = LUGRE__V1__REQUEST__BODY_CREATE, q->create = &g->c;
    s_req("create_stream_rk4", q);
    g->c2 = (Lugre__V1__Create)LUGRE__V1__CREATE__INIT;
    g->c2.mode = LUGRE__V1__MODE__REALTIME, g->c2.realtime_factor = 100, g->c2.idle_timeout_s = 1;
    q->create = &g->c2;
    s_req("create_realtime", q);
    g->ref = (Lugre__V1__SessionRef)LUGRE__V1__SESSION_REF__INIT;
    g->ref.session_id = 1;
    q->body_case = LUGRE__V1__REQUEST__BODY_GET, q->get = &g->ref;
    s_req("get", q);
    q->body_case = LUGRE__V1__REQUEST__BODY_RESET, q->reset = &g->ref;
    s_req("reset", q);
    q->body_case = LUGRE__V1__REQUEST__BODY_SNAPSHOT, q->snapshot = &g->ref;
    s_req("snapshot", q);
    g->ref.session_id = 3;
    q->body_case = LUGRE__V1__REQUEST__BODY_DESTROY, q->destroy = &g->ref;
    s_req("destroy", q);
}

/* One valid request of each kind that drives or reads a session, a file each. */
static void s_singles_steps(s_gen *g)
{
    Lugre__V1__Request *q = &g->q;
    g->st = (Lugre__V1__Step)LUGRE__V1__STEP__INIT;
    g->in = (Lugre__V1__Inputs)LUGRE__V1__INPUTS__INIT;
    g->in.vp = 0.5, g->in.u = 0.1;
    g->st.session_id = 1, g->st.expected_step = 0, g->st.count = 10, g->st.set_inputs = 1;
    g->st.inputs = &g->in;
    q->body_case = LUGRE__V1__REQUEST__BODY_STEP, q->step = &g->st;
    s_req("step", q);
    g->cf = (Lugre__V1__Configure)LUGRE__V1__CONFIGURE__INIT;
    g->cf.session_id = 1, g->cf.n_params = 1, g->cf.params = g->pp;
    q->body_case = LUGRE__V1__REQUEST__BODY_CONFIGURE, q->configure = &g->cf;
    s_req("configure", q);
    g->si = (Lugre__V1__SetInputs)LUGRE__V1__SET_INPUTS__INIT;
    g->si.session_id = 1, g->si.inputs = &g->in;
    q->body_case = LUGRE__V1__REQUEST__BODY_SET_INPUTS, q->set_inputs = &g->si;
    s_req("set_inputs", q);
    g->run = (Lugre__V1__Run)LUGRE__V1__RUN__INIT;
    g->run.session_id = 1, g->run.until = 0.2;
    q->body_case = LUGRE__V1__REQUEST__BODY_RUN, q->run = &g->run;
    s_req("run", q);
    g->rt = (Lugre__V1__ReadTrace)LUGRE__V1__READ_TRACE__INIT;
    g->rt.session_id = 1, g->rt.from_seq = 1, g->rt.max_samples = 10;
    q->body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE, q->read_trace = &g->rt;
    s_req("read_trace", q);
    g->li = (Lugre__V1__Linearize)LUGRE__V1__LINEARIZE__INIT;
    g->li.preset = (char *)"paper-fig4";
    q->body_case = LUGRE__V1__REQUEST__BODY_LINEARIZE, q->linearize = &g->li;
    s_req("linearize", q);
}

/* BatchStep: two sessions (one with inputs) and an unknown one; then sent twice (a retry). */
static void s_batch(s_gen *g)
{
    for (int i = 0; i < 3; i++) {
        g->bs[i] = (Lugre__V1__Step)LUGRE__V1__STEP__INIT;
        g->bsp[i] = &g->bs[i];
    }
    g->bs[0].session_id = 1, g->bs[0].count = 2, g->bs[0].set_inputs = 1, g->bs[0].inputs = &g->in;
    g->bs[1].session_id = 2, g->bs[1].count = 1;
    g->bs[2].session_id = 99, g->bs[2].count = 1;
    g->bst = (Lugre__V1__BatchStep)LUGRE__V1__BATCH_STEP__INIT;
    g->bst.n_steps = 3, g->bst.steps = g->bsp;
    g->q.body_case = LUGRE__V1__REQUEST__BODY_BATCH_STEP, g->q.batch_step = &g->bst;
    s_req("batch_step", &g->q);
    static uint8_t two[1 << 12];
    size_t k = s_frame(two, 0, &g->q, 30);
    k = s_frame(two, k, &g->q, 30);
    s_file("fuzz_request", "seq_batch_step_retry", two, k, NULL, 0);
}

/* A Restore of a real Snapshot (kept in g->snap), into a new session and in place. */
static int s_restore(s_gen *g)
{
    g->ref.session_id = 1;
    g->q.body_case = LUGRE__V1__REQUEST__BODY_SNAPSHOT, g->q.snapshot = &g->ref;
    fuzz_request(g->svc, &g->q, &g->snap_bytes, &g->snap_len);
    g->snap = lugre__v1__reply__unpack(NULL, g->snap_len, g->snap_bytes);
    if (!g->snap || !g->snap->snapshot)
        return 1;
    g->rs = (Lugre__V1__Restore)LUGRE__V1__RESTORE__INIT;
    g->rs.snapshot = g->snap->snapshot->snapshot;
    g->q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE, g->q.restore = &g->rs;
    s_req("restore_fork", &g->q);
    g->rs.session_id = 1;
    s_req("restore_in_place", &g->q);
    return 0;
}

/* Sequences of requests in one file: step, step again (a retry: same id), snapshot, get; run,
 * restore, read trace. */
static void s_sequences(s_gen *g)
{
    Lugre__V1__Request *q = &g->q;
    static uint8_t seq[1 << 16];
    size_t n = 0;
    g->st.set_inputs = 0;
    q->body_case = LUGRE__V1__REQUEST__BODY_STEP, q->step = &g->st;
    n = s_frame(seq, n, q, 9);
    n = s_frame(seq, n, q, 9);
    q->body_case = LUGRE__V1__REQUEST__BODY_SNAPSHOT, q->snapshot = &g->ref;
    n = s_frame(seq, n, q, 10);
    q->body_case = LUGRE__V1__REQUEST__BODY_GET, q->get = &g->ref;
    n = s_frame(seq, n, q, 11);
    s_file("fuzz_request", "seq_step_retry_snapshot_get", seq, n, NULL, 0);
    n = 0;
    q->body_case = LUGRE__V1__REQUEST__BODY_RUN, q->run = &g->run;
    g->run.session_id = 2, g->run.until = 0;
    n = s_frame(seq, n, q, 12);
    q->body_case = LUGRE__V1__REQUEST__BODY_RESTORE, q->restore = &g->rs;
    g->rs.session_id = 2;
    n = s_frame(seq, n, q, 13);
    q->body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE, q->read_trace = &g->rt;
    n = s_frame(seq, n, q, 14);
    s_file("fuzz_request", "seq_run_restore_trace", seq, n, NULL, 0);
}

/* A client with a client_id: create, its retry, a step, its retry, a stale duplicate, the same
 * id reused for other bytes, destroy and its retry (the retry cache). */
static void s_client_id_sequence(s_gen *g)
{
    Lugre__V1__Request *q = &g->q;
    static uint8_t seq[1 << 16];
    size_t n = 0;
    q->client_id = 0x243f6a8885a308d3ull;
    q->body_case = LUGRE__V1__REQUEST__BODY_CREATE, q->create = &g->c;
    n = s_frame(seq, n, q, 20);
    n = s_frame(seq, n, q, 20);
    g->st.session_id = 4, g->st.expected_step = 0, g->st.count = 3;
    q->body_case = LUGRE__V1__REQUEST__BODY_STEP, q->step = &g->st;
    n = s_frame(seq, n, q, 21);
    n = s_frame(seq, n, q, 21);
    n = s_frame(seq, n, q, 19);
    g->st.count = 4;
    n = s_frame(seq, n, q, 21);
    g->ref.session_id = 4;
    q->body_case = LUGRE__V1__REQUEST__BODY_DESTROY, q->destroy = &g->ref;
    n = s_frame(seq, n, q, 22);
    n = s_frame(seq, n, q, 22);
    s_file("fuzz_request", "seq_client_id_retries", seq, n, NULL, 0);
    q->client_id = 0;
    g->st.session_id = 1;
    g->ref.session_id = 1;
}

/* Snapshot blobs and session files of the fuzz service's sessions, session 1 stepped first (a
 * cached reply in its file). */
static int s_session_files(s_gen *g)
{
    static const uint8_t zero = 0;
    g->st.expected_step = 0, g->st.count = 5;
    g->q.body_case = LUGRE__V1__REQUEST__BODY_STEP, g->q.step = &g->st;
    g->q.client_id = 0x13198a2e03707344ull; /* recorded with the reply (format 2) */
    fuzz_request(g->svc, &g->q, NULL, NULL);
    g->q.client_id = 0;
    for (uint32_t id = 1; id <= FUZZ_SESSIONS; id++) {
        lugri_session *s = lugri_registry_get(g->svc->reg, id);
        uint8_t *file;
        size_t flen;
        if (!s || lugri_checkpoint_encode(s, &file, &flen) != LUGRE_OK)
            return 1;
        char name[32];
        snprintf(name, sizeof name, "session_%u", id);
        s_file("fuzz_session_file", name, &zero, 1, file, flen);
        lugri_persist_record rec;
        char err[256];
        if (lugri_persist_decode(file, flen, &rec, err, sizeof err) != LUGRE_OK)
            return 1;
        s_file("fuzz_snapshot", name, &zero, 1, rec.snapshot, rec.snapshot_len);
        free(file);
    }
    return 0;
}

/* A session made by a client with a client_id: its file keeps the Create's retry entry (format
 * 3). */
static int s_made_file(s_gen *g)
{
    static const uint8_t zero = 0;
    Lugre__V1__Create cm = LUGRE__V1__CREATE__INIT;
    cm.label = (char *)"made";
    g->q.body_case = LUGRE__V1__REQUEST__BODY_CREATE, g->q.create = &cm;
    g->q.client_id = 0xa4093822299f31d0ull;
    g->q.request_id = 30;
    uint8_t *mrep;
    size_t mrlen;
    fuzz_request(g->svc, &g->q, &mrep, &mrlen);
    g->q.client_id = 0;
    Lugre__V1__Reply *mr = lugre__v1__reply__unpack(NULL, mrlen, mrep);
    lugri_session *made = mr ? lugri_registry_get(g->svc->reg, mr->create->info->id) : NULL;
    lugre__v1__reply__free_unpacked(mr, NULL);
    free(mrep);
    uint8_t *mfile;
    size_t mflen;
    if (!made || !lugri_session_has_made(made) ||
        lugri_checkpoint_encode(made, &mfile, &mflen) != LUGRE_OK)
        return 1;
    s_file("fuzz_session_file", "session_made", &zero, 1, mfile, mflen);
    free(mfile);
    return 0;
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_corpus DIR\n");
        return 2;
    }
    s_dir = argv[1];
    mkdir(s_dir, 0755);
    static s_gen g; /* its bodies point at each other: one place for the whole run */
    g.svc = fuzz_service();
    s_singles_sessions(&g);
    s_singles_steps(&g);
    s_batch(&g);
    if (s_restore(&g) != 0)
        return 1;
    s_sequences(&g);
    s_client_id_sequence(&g);
    if (s_session_files(&g) != 0 || s_made_file(&g) != 0)
        return 1;
    static const uint8_t zero = 0;
    s_file("fuzz_snapshot", "restored_blob", &zero, 1, g.snap->snapshot->snapshot.data,
           g.snap->snapshot->snapshot.len);
    lugre__v1__reply__free_unpacked(g.snap, NULL);
    free(g.snap_bytes);
    lugri_service_destroy(&g.svc);
    return 0;
}
