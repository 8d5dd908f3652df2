# Found by fuzz_pcd: a header line of only a tab made PCL's reader crash (SEGV in PCDReader::read).
source: {type: pcd, path: fuzz_pcd_whitespace_header_line.pcd}
