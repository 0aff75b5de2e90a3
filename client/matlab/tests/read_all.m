function tr = read_all(c, id)
% READ_ALL  Every sample still in a session's ring, read in batches of the daemon's size:
% a struct of columns as read_trace returns them.
  tr = c.read_trace(id, 0);
  start = tr.first_seq;
  cols = {'seq', 't', 'x', 'v', 'z', 'l', 'F', 'vp', 'u'};
  while tr.seq(end) + 1 < tr.next_seq
    more = c.read_trace(id, tr.seq(end) + 1);
    for k = 1:numel(cols)
      tr.(cols{k}) = [tr.(cols{k}); more.(cols{k})];
    end
    tr.next_seq = more.next_seq;
  end
  assert(tr.seq(1) == start && all(diff(tr.seq) == 1));
end
