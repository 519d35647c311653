import sys, re, numpy as np
from scipy.spatial.transform import Rotation as Rot
src, out, axis, deg = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
text = open(src).read()
def fix(block):
    r = re.search(r'rotation = \[([^\]]*)\]', block); t = re.search(r'translation = \[([^\]]*)\]', block)
    R = Rot.from_rotvec([float(v) for v in r.group(1).split(',')]).as_matrix()
    tv = np.array([float(v) for v in t.group(1).split(',')])
    ax = {'roll': [0,0,1], 'pan': [0,1,0], 'tilt': [1,0,0]}[axis]
    D = Rot.from_rotvec(np.radians(deg) * np.array(ax, float)).as_matrix()
    R2 = D @ R; t2 = D @ tv
    block = block.replace(r.group(0), 'rotation = [%s]' % ', '.join(repr(float(v)) for v in Rot.from_matrix(R2).as_rotvec()))
    block = block.replace(t.group(0), 'translation = [%s]' % ', '.join(repr(float(v)) for v in t2))
    return block
parts = re.split(r'(?m)^(?=\[)', text)
open(out, 'w').write(''.join(fix(p) if 'rotation =' in p else p for p in parts))
