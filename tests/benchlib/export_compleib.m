% Export COMPleib plants to a plain-text file read by tests/benchlib/convert_compleib.py.
%
% Usage (GNU Octave, with COMPleib.m and its .mat files on the path):
%   octave --no-gui -q --eval "addpath('<dir of COMPleib.m>'); export_compleib('<out.txt>', 30)"
%
% Only plants with nx <= maxn are written. Matrices are written row-major with %.17g.
function export_compleib(outfile, maxn)
  names = {};
  txt = fileread(which('COMPleib'));
  toks = regexp(txt, "strmatch\\('([A-Za-z0-9_]+)'", 'tokens');
  for k = 1:numel(toks); names{end+1} = toks{k}{1}; end
  fid = fopen(outfile, 'w');
  mats = {'A','B1','B','C1','C','D11','D12','D21'};
  for k = 1:numel(names)
    name = names{k};
    try
      [A,B1,B,C1,C,D11,D12,D21,nx,nw,nu,nz,ny] = COMPleib(name);
    catch err
      fprintf(fid, 'SKIP %s error %s\n', name, strrep(err.message, sprintf('\n'), ' '));
      continue
    end
    if size(A,1) > maxn
      fprintf(fid, 'SKIP %s nx %d\n', name, size(A,1));
      continue
    end
    vals = {A,B1,B,C1,C,D11,D12,D21};
    fprintf(fid, 'PLANT %s\n', name);
    for j = 1:numel(mats)
      M = full(vals{j});
      fprintf(fid, 'MATRIX %s %d %d\n', mats{j}, size(M,1), size(M,2));
      for r = 1:size(M,1)
        fprintf(fid, '%.17g ', M(r,:)); fprintf(fid, '\n');
      end
    end
    fprintf(fid, 'END\n');
  end
  fclose(fid);
end
