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

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: gen_corpus DIR\n");
        return 2;
    }
    s_dir = argv[1];
    mkdir(s_dir, 0755);
    lugri_service *svc = fuzz_service();

    /* ---- requests ---- */
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Hello h = LUGRE__V1__HELLO__INIT;
    h.major = 1, h.client = (char *)"gen_corpus";
    q.body_case = LUGRE__V1__REQUEST__BODY_HELLO, q.hello = &h;
    s_req("hello", &q);
    Lugre__V1__List ls = LUGRE__V1__LIST__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_LIST, q.list = &ls;
    s_req("list", &q);
    Lugre__V1__Stats sts = LUGRE__V1__STATS__INIT;
    q.body_case = LUGRE__V1__REQUEST__BODY_STATS, q.stats = &sts;
    s_req("stats", &q);
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__StreamSettings ss = LUGRE__V1__STREAM_SETTINGS__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    Lugre__V1__Param p = LUGRE__V1__PARAM__INIT, *pp[1] = {&p};
    p.name = (char *)"sigma0", p.value = 1000;
    ss.enabled = 1, ss.batch_samples = 8, ss.decimation = 2;
    so.method = LUGRE__V1__METHOD__RK4, so.dt = 0.005;
    c.preset = (char *)"paper-sigma2-0.2", c.label = (char *)"seed", c.n_params = 1;
    c.params = pp, c.stream = &ss, c.solver = &so, c.ring_capacity = 64;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE, q.create = &c;
    s_req("create_stream_rk4", &q);
    Lugre__V1__Create c2 = LUGRE__V1__CREATE__INIT;
    c2.mode = LUGRE__V1__MODE__REALTIME, c2.realtime_factor = 100, c2.idle_timeout_s = 1;
    q.create = &c2;
    s_req("create_realtime", &q);
    Lugre__V1__SessionRef ref = LUGRE__V1__SESSION_REF__INIT;
    ref.session_id = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_GET, q.get = &ref;
    s_req("get", &q);
    q.body_case = LUGRE__V1__REQUEST__BODY_RESET, q.reset = &ref;
    s_req("reset", &q);
    q.body_case = LUGRE__V1__REQUEST__BODY_SNAPSHOT, q.snapshot = &ref;
    s_req("snapshot", &q);
    ref.session_id = 3;
    q.body_case = LUGRE__V1__REQUEST__BODY_DESTROY, q.destroy = &ref;
    s_req("destroy", &q);
    Lugre__V1__Step st = LUGRE__V1__STEP__INIT;
    Lugre__V1__Inputs in = LUGRE__V1__INPUTS__INIT;
    in.vp = 0.5, in.u = 0.1;
    st.session_id = 1, st.expected_step = 0, st.count = 10, st.set_inputs = 1, st.inputs = &in;
    q.body_case = LUGRE__V1__REQUEST__BODY_STEP, q.step = &st;
    s_req("step", &q);
    Lugre__V1__Configure cf = LUGRE__V1__CONFIGURE__INIT;
    cf.session_id = 1, cf.n_params = 1, cf.params = pp;
    q.body_case = LUGRE__V1__REQUEST__BODY_CONFIGURE, q.configure = &cf;
    s_req("configure", &q);
    Lugre__V1__SetInputs si = LUGRE__V1__SET_INPUTS__INIT;
    si.session_id = 1, si.inputs = &in;
    q.body_case = LUGRE__V1__REQUEST__BODY_SET_INPUTS, q.set_inputs = &si;
    s_req("set_inputs", &q);
    Lugre__V1__Run run = LUGRE__V1__RUN__INIT;
    run.session_id = 1, run.until = 0.2;
    q.body_case = LUGRE__V1__REQUEST__BODY_RUN, q.run = &run;
    s_req("run", &q);
    Lugre__V1__ReadTrace rt = LUGRE__V1__READ_TRACE__INIT;
    rt.session_id = 1, rt.from_seq = 1, rt.max_samples = 10;
    q.body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE, q.read_trace = &rt;
    s_req("read_trace", &q);
    Lugre__V1__Linearize li = LUGRE__V1__LINEARIZE__INIT;
    li.preset = (char *)"paper-fig4";
    q.body_case = LUGRE__V1__REQUEST__BODY_LINEARIZE, q.linearize = &li;
    s_req("linearize", &q);
    /* BatchStep: two sessions (one with inputs) and an unknown one; then sent twice (a retry) */
    Lugre__V1__Step bs[3] = {LUGRE__V1__STEP__INIT, LUGRE__V1__STEP__INIT, LUGRE__V1__STEP__INIT};
    Lugre__V1__Step *bsp[3] = {&bs[0], &bs[1], &bs[2]};
    bs[0].session_id = 1, bs[0].count = 2, bs[0].set_inputs = 1, bs[0].inputs = &in;
    bs[1].session_id = 2, bs[1].count = 1;
    bs[2].session_id = 99, bs[2].count = 1;
    Lugre__V1__BatchStep bst = LUGRE__V1__BATCH_STEP__INIT;
    bst.n_steps = 3, bst.steps = bsp;
    q.body_case = LUGRE__V1__REQUEST__BODY_BATCH_STEP, q.batch_step = &bst;
    s_req("batch_step", &q);
    {
        static uint8_t two[1 << 12];
        size_t k = s_frame(two, 0, &q, 30);
        k = s_frame(two, k, &q, 30);
        s_file("fuzz_request", "seq_batch_step_retry", two, k, NULL, 0);
    }
    /* a Restore of a real Snapshot, into a new session and in place */
    ref.session_id = 1;
    q.body_case = LUGRE__V1__REQUEST__BODY_SNAPSHOT, q.snapshot = &ref;
    uint8_t *rep;
    size_t replen;
    fuzz_request(svc, &q, &rep, &replen);
    Lugre__V1__Reply *r = lugre__v1__reply__unpack(NULL, replen, rep);
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    rs.snapshot = r->snapshot->snapshot;
    q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE, q.restore = &rs;
    s_req("restore_fork", &q);
    rs.session_id = 1;
    s_req("restore_in_place", &q);
    /* sequences: step, step again (a retry: same id), snapshot, get */
    static uint8_t seq[1 << 16];
    size_t n = 0;
    st.set_inputs = 0;
    q.body_case = LUGRE__V1__REQUEST__BODY_STEP, q.step = &st;
    n = s_frame(seq, n, &q, 9);
    n = s_frame(seq, n, &q, 9);
    q.body_case = LUGRE__V1__REQUEST__BODY_SNAPSHOT, q.snapshot = &ref;
    n = s_frame(seq, n, &q, 10);
    q.body_case = LUGRE__V1__REQUEST__BODY_GET, q.get = &ref;
    n = s_frame(seq, n, &q, 11);
    s_file("fuzz_request", "seq_step_retry_snapshot_get", seq, n, NULL, 0);
    n = 0;
    q.body_case = LUGRE__V1__REQUEST__BODY_RUN, q.run = &run;
    run.session_id = 2, run.until = 0;
    n = s_frame(seq, n, &q, 12);
    q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE, q.restore = &rs;
    rs.session_id = 2;
    n = s_frame(seq, n, &q, 13);
    q.body_case = LUGRE__V1__REQUEST__BODY_READ_TRACE, q.read_trace = &rt;
    n = s_frame(seq, n, &q, 14);
    s_file("fuzz_request", "seq_run_restore_trace", seq, n, NULL, 0);
    /* a client with a client_id: create, its retry, a step, its retry, a stale duplicate,
     * the same id reused for other bytes, destroy and its retry (the retry cache) */
    n = 0;
    q.client_id = 0x243f6a8885a308d3ull;
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE, q.create = &c;
    n = s_frame(seq, n, &q, 20);
    n = s_frame(seq, n, &q, 20);
    st.session_id = 4, st.expected_step = 0, st.count = 3;
    q.body_case = LUGRE__V1__REQUEST__BODY_STEP, q.step = &st;
    n = s_frame(seq, n, &q, 21);
    n = s_frame(seq, n, &q, 21);
    n = s_frame(seq, n, &q, 19);
    st.count = 4;
    n = s_frame(seq, n, &q, 21);
    ref.session_id = 4;
    q.body_case = LUGRE__V1__REQUEST__BODY_DESTROY, q.destroy = &ref;
    n = s_frame(seq, n, &q, 22);
    n = s_frame(seq, n, &q, 22);
    s_file("fuzz_request", "seq_client_id_retries", seq, n, NULL, 0);
    q.client_id = 0;
    st.session_id = 1;
    ref.session_id = 1;

    /* ---- snapshot blobs and session files of the three sessions ---- */
    st.expected_step = 0, st.count = 5; /* session 1 stepped: a cached reply in its file */
    q.body_case = LUGRE__V1__REQUEST__BODY_STEP, q.step = &st;
    q.client_id = 0x13198a2e03707344ull; /* recorded with the reply (format 2) */
    fuzz_request(svc, &q, NULL, NULL);
    q.client_id = 0;
    const uint8_t zero = 0;
    for (uint32_t id = 1; id <= FUZZ_SESSIONS; id++) {
        lugri_session *s = lugri_registry_get(svc->reg, id);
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
    /* a session made by a client with a client_id: its file keeps the Create's retry entry
     * (format 3) */
    Lugre__V1__Create cm = LUGRE__V1__CREATE__INIT;
    cm.label = (char *)"made";
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE, q.create = &cm;
    q.client_id = 0xa4093822299f31d0ull;
    q.request_id = 30;
    uint8_t *mrep;
    size_t mrlen;
    fuzz_request(svc, &q, &mrep, &mrlen);
    q.client_id = 0;
    Lugre__V1__Reply *mr = lugre__v1__reply__unpack(NULL, mrlen, mrep);
    lugri_session *made = mr ? lugri_registry_get(svc->reg, mr->create->info->id) : NULL;
    lugre__v1__reply__free_unpacked(mr, NULL);
    free(mrep);
    uint8_t *mfile;
    size_t mflen;
    if (!made || !lugri_session_has_made(made) ||
        lugri_checkpoint_encode(made, &mfile, &mflen) != LUGRE_OK)
        return 1;
    s_file("fuzz_session_file", "session_made", &zero, 1, mfile, mflen);
    free(mfile);
    s_file("fuzz_snapshot", "restored_blob", &zero, 1, r->snapshot->snapshot.data,
           r->snapshot->snapshot.len);
    lugre__v1__reply__free_unpacked(r, NULL);
    free(rep);
    lugri_service_destroy(&svc);
    return 0;
}
